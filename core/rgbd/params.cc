#include "core/rgbd/params.h"

#include <cstdio>
#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "core/sim/params.h"

namespace percept::rgbd {
namespace {

sim::ParamList MrfParams(MrfOptions& o) {
  return {{"words", &o.vocabulary.words},
          {"subsample", &o.vocabulary.subsample},
          {"steps_per_word", &o.vocabulary.steps_per_word},
          {"seed", &o.vocabulary.seed},
          {"region_size", &o.slic.region_size},
          {"compactness", &o.slic.compactness},
          {"depth_scale", &o.slic.depth_scale},
          {"slic_iterations", &o.slic.iterations},
          {"slic_metric", &o.slic.metric},
          {"metric_size", &o.slic.metric_size},
          {"slic_search_3d", &o.slic.search_3d},
          {"slic_search_radius", &o.slic.search_radius},
          {"slic_opencv", &o.slic.opencv},
          {"sift_size", &o.features.sift_size},
          {"lab_weight", &o.features.lab_weight},
          {"shape_radius", &o.features.shape_radius},
          {"surface_stride", &o.features.surface_stride},
          {"color", &o.weights.color},
          {"shape", &o.weights.shape},
          {"geom", &o.weights.geom},
          {"prior", &o.weights.prior},
          {"normals", &o.weights.normals},
          {"depth", &o.weights.depth},
          {"baseline", &o.weights.baseline},
          {"baseline_cue", &o.baseline_cue},
          {"object_bias", &o.object_bias},
          {"refine_from_baseline", &o.refine_from_baseline},
          {"refine_ground_height", &o.refine_ground_height},
          {"refine_wall_distance", &o.refine_wall_distance},
          {"depth_delta", &o.depth_delta},
          {"depth_sigma", &o.depth_sigma},
          {"angle_bins", &o.angle_bins},
          {"laplace", &o.laplace},
          {"unknown_below", &o.unknown_below},
          {"neighbours_3d", &o.neighbours_3d},
          {"neighbour_radius", &o.neighbour_radius},
          {"world_positions", &o.world_positions},
          {"up_x", &o.up.x()},
          {"up_y", &o.up.y()},
          {"up_z", &o.up.z()},
          {"height_edges", &o.height_edges},
          {"level_height", &o.level_height},
          {"learn_weights", &o.learn_weights},
          {"validation_share", &o.validation_share}};
}

sim::ParamList GeometricParams(GeometricOptions& o) {
  return {{"voxel_size", &o.voxel_size},
          {"outlier_neighbours", &o.outlier_neighbours},
          {"outlier_stddev", &o.outlier_stddev},
          {"ground_a", &o.ground_plane[0]},
          {"ground_b", &o.ground_plane[1]},
          {"ground_c", &o.ground_plane[2]},
          {"ground_d", &o.ground_plane[3]},
          {"estimate_ground", &o.estimate_ground},
          {"up_x", &o.up.x()},
          {"up_y", &o.up.y()},
          {"up_z", &o.up.z()},
          {"ground_search_deg", &o.ground_search_deg},
          {"ground_distance", &o.ground_distance},
          {"ground_normal_deg", &o.ground_normal_deg},
          {"normal_smoothing", &o.normal_smoothing},
          {"normal_stride", &o.normal_stride},
          {"wall_distance", &o.wall_distance},
          {"wall_angle_deg", &o.wall_angle_deg},
          {"wall_behind_share", &o.wall_behind_share},
          {"wall_min_area", &o.wall_min_area},
          {"wall_cluster_tolerance", &o.wall_cluster_tolerance},
          {"max_walls", &o.max_walls},
          {"cluster_tolerance", &o.cluster_tolerance},
          {"min_cluster_voxels", &o.min_cluster_voxels},
          {"plane_distance", &o.plane_distance},
          {"plane_angle_deg", &o.plane_angle_deg},
          {"min_plane_voxels", &o.min_plane_voxels}};
}

absl::Status Apply(const sim::ParamList& params, const OptionMap& values) {
  for (const auto& [key, value] : values) {
    absl::Status st = sim::SetParam(params, key, value);
    if (absl::IsNotFound(st)) {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown parameter '", key, "'; valid: ", sim::ParamNames(params)));
    }
    if (!st.ok()) return st;
  }
  return absl::OkStatus();
}

std::string Format(const sim::Param& p) {
  struct Visitor {
    std::string operator()(double* v) const {
      // The shortest of %.15g / %.17g that reads back exactly.
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%.15g", *v);
      if (std::strtod(buffer, nullptr) != *v) std::snprintf(buffer, sizeof buffer, "%.17g", *v);
      return buffer;
    }
    std::string operator()(int* v) const { return std::to_string(*v); }
    std::string operator()(bool* v) const { return *v ? "true" : "false"; }
    std::string operator()(uint64_t* v) const { return std::to_string(*v); }
    std::string operator()(std::string* v) const { return *v; }
  };
  return std::visit(Visitor{}, p.field);
}

OptionMap ToMap(const sim::ParamList& params) {
  OptionMap out;
  for (const auto& p : params) out[p.name] = Format(p);
  return out;
}

}  // namespace

absl::Status SetMrfOptions(const OptionMap& values, MrfOptions* options) {
  OptionMap rest = values;
  if (auto it = rest.find("regularization"); it != rest.end()) {
    const std::string v = it->second;
    rest.erase(it);
    rest.try_emplace("normals", v);
    rest.try_emplace("depth", v);
  }
  if (auto st = Apply(MrfParams(*options), rest); !st.ok()) return st;
  return options->Validate();
}

absl::Status SetGeometricOptions(const OptionMap& values, GeometricOptions* options) {
  if (auto st = Apply(GeometricParams(*options), values); !st.ok()) return st;
  return options->Validate();
}

OptionMap MrfOptionsMap(const MrfOptions& options) {
  MrfOptions copy = options;
  return ToMap(MrfParams(copy));
}

OptionMap GeometricOptionsMap(const GeometricOptions& options) {
  GeometricOptions copy = options;
  return ToMap(GeometricParams(copy));
}

}  // namespace percept::rgbd
