// percept_completion_eval: the experiment of the amn paper, section 4, on
// simulated facades (core/sim: facade scenes with trees, tilting laser).
// An amn is trained on the scans of the training seeds; on each test seed
// it labels the scan (accuracy on wall / window / gutter), then the windows
// are completed (core/completion). The ground truth of every window: its
// points in a second scan of the same scene without the trees (what the
// laser sees unoccluded) and its true surfaces (the scene's meshes). For
// windows occluded by 20-60 % it reports completeness (share of the
// unoccluded points within 3 cm of the completed mesh), accuracy (share of
// the mesh within 3 cm of the true surfaces), the Chamfer distance with
// and without completion, and the adjusted Rand index of the sub-classes
// against the true window kinds; the same scores for the baseline, hole
// filling by linear interpolation (core/completion/hole_filling.h) of the
// window's entity on cells of --baseline-cell metres (default 0.1: twice
// the ~5 cm spacing of these scans). One JSON object on stdout.
//
//   percept_completion_eval [--train 1,2,3] [--test 101,...,106]
//                           [--param KEY=VALUE]... [--option KEY=VALUE]...
//                           [--baseline-cell METRES] [--entities 1] [--diagnose 1]
//
// --param goes to the amn (its labels, and so every figure, are the same
// for any threads value and from run to run), --option to core/completion.
// --entities 1 adds every window entity's box, sub-class and pose error;
// --diagnose 1 adds per scored window where the errors lie: the share of
// the mesh, the placed prototype points and the entity's own points
// farther than 3 cm from the true surface, and of the true returns
// farther than 3 cm from the mesh / prototype, each split by the part of
// the window (WindowPart: back, frame plane, reveals, niche air, in front,
// wall plane, beside, behind) and by distance band; the mesh extents; and
// on stderr, per scene, how the mixed-pixel test (mixed_pixels.h) fares on
// the window points against the simulator's artifact flags.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "core/amn/amn.h"
#include "core/cloud/label_map.h"
#include "core/completion/completion.h"
#include "core/completion/hole_filling.h"
#include "core/completion/mixed_pixels.h"
#include "core/eval/adjusted_rand.h"
#include "core/eval/confusion.h"
#include "core/eval/surface_distance.h"
#include "core/sim/labels.h"
#include "core/sim/laser.h"
#include "core/sim/ray_caster.h"
#include "core/sim/scenes.h"
#include "tests/bench/completion_laser.h"

namespace {

using namespace percept;
using Clock = std::chrono::steady_clock;
namespace facade = sim::labels::facade;

constexpr double kNear = 0.03;  // Metres: "within 3 cm".

[[noreturn]] void Fail(const std::string& message) {
  std::cerr << "percept_completion_eval: " << message << "\n";
  std::exit(2);
}

template <typename T>
T Check(absl::StatusOr<T> value) {
  if (!value.ok()) Fail(std::string(value.status().message()));
  return *std::move(value);
}

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

struct Args {
  std::vector<uint64_t> train = {1, 2, 3}, test = {101, 102, 103, 104, 105, 106};
  std::map<std::string, std::string> amn, completion;
  double baseline_cell = 0.1;
  bool entities = false;  // --entities 1: every window entity's features in the output.
  bool diagnose = false;  // --diagnose 1: where each scored window's errors lie.
};

std::vector<uint64_t> Seeds(const std::string& text) {
  std::vector<uint64_t> seeds;
  for (absl::string_view part : absl::StrSplit(text, ',', absl::SkipEmpty())) {
    uint64_t seed = 0;
    if (!absl::SimpleAtoi(part, &seed)) Fail("bad seed list " + text);
    seeds.push_back(seed);
  }
  return seeds;
}

Args Parse(int argc, char** argv) {
  Args args;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) Fail(flag + " needs a value");
    const std::string value = argv[++i];
    const size_t eq = value.find('=');
    if (flag == "--train") {
      args.train = Seeds(value);
    } else if (flag == "--test") {
      args.test = Seeds(value);
    } else if (flag == "--baseline-cell") {
      if (!absl::SimpleAtod(value, &args.baseline_cell) || !(args.baseline_cell > 0))
        Fail("--baseline-cell needs metres > 0");
    } else if (flag == "--entities") {
      args.entities = value == "1";
    } else if (flag == "--diagnose") {
      args.diagnose = value == "1";
    } else if ((flag == "--param" || flag == "--option") && eq != std::string::npos) {
      (flag == "--param" ? args.amn : args.completion)[value.substr(0, eq)] = value.substr(eq + 1);
    } else {
      Fail("unknown or malformed flag " + flag + " " + value);
    }
  }
  return args;
}

sim::Scene WithoutTrees(const sim::Scene& scene) {
  sim::Scene out;
  out.family = scene.family;
  out.classes = scene.classes;
  out.laser_pose = scene.laser_pose;
  out.objects = scene.objects;
  for (const auto& m : scene.meshes()) {
    if (m.surface.label != facade::kTree)
      out.AddMesh(m.mesh, Eigen::Isometry3d::Identity(), m.surface);
  }
  for (const auto& p : scene.point_models()) {
    if (p.surface.label != facade::kTree) {
      out.AddPoints(p.points, p.radius, Eigen::Isometry3d::Identity(), p.surface);
    }
  }
  return out;
}

struct Scan {
  cloud::PointCloud cloud;
  cloud::Points points;
  std::vector<int32_t> raw, instance, artifact;
};

Scan ScanScene(const sim::Scene& scene, uint64_t seed) {
  auto caster = Check(sim::RayCaster::Create(scene));
  Scan s;
  s.cloud =
      Check(sim::ScanLaser(*caster, scene.laser_pose, bench::FacadeExperimentLaser(seed))).cloud;
  s.points = Check(cloud::ReadPoints(s.cloud));
  s.raw = Check(cloud::ReadIntField(s.cloud, "label"));
  s.instance = Check(cloud::ReadIntField(s.cloud, "instance"));
  s.artifact = Check(cloud::ReadIntField(s.cloud, "artifact"));
  return s;
}

completion::TriangleMesh TrueSurface(const sim::Scene& scene, int32_t instance) {
  completion::TriangleMesh out;
  for (const auto& m : scene.meshes()) {
    if (m.surface.instance != instance) continue;
    const uint32_t base = static_cast<uint32_t>(out.vertices.size());
    out.vertices.insert(out.vertices.end(), m.mesh.vertices.begin(), m.mesh.vertices.end());
    for (const auto& t : m.mesh.triangles) {
      out.triangles.push_back({base + t.x(), base + t.y(), base + t.z()});
    }
  }
  return out;
}

// The diagnostic "true pose" completion of an entity: its sub-class's
// members moved into the entity's place by their TRUE relative poses (the
// simulator's window frames), merged, voxel-averaged and meshed as
// core/completion does. What the method would reach with perfect poses,
// for telling pose errors from meshing and sub-class errors.
completion::TriangleMesh TruePoseMesh(const completion::Result& result,
                                      const completion::Entity& target,
                                      const std::vector<Eigen::Isometry3d>& true_pose,
                                      const cloud::Points& points,
                                      const completion::Options& options) {
  cloud::Points merged;
  for (const auto& proto : result.prototypes) {
    if (proto.label != target.label || proto.subclass != target.subclass) continue;
    for (int e : proto.entities) {
      const Eigen::Isometry3f to_target =
          (true_pose[target.id] * true_pose[e].inverse()).cast<float>();
      for (uint32_t i : result.entities[e].indices) merged.push_back(to_target * points[i]);
    }
  }
  std::map<std::array<int64_t, 3>, std::pair<Eigen::Vector3d, int>> cells;
  for (const auto& p : merged) {
    const double v = options.prototype_voxel;
    auto& cell = cells
                     .try_emplace({static_cast<int64_t>(std::floor(p.x() / v)),
                                   static_cast<int64_t>(std::floor(p.y() / v)),
                                   static_cast<int64_t>(std::floor(p.z() / v))},
                                  Eigen::Vector3d::Zero(), 0)
                     .first->second;
    cell.first += p.cast<double>();
    ++cell.second;
  }
  cloud::Points averaged;
  for (const auto& [key, cell] : cells)
    averaged.push_back((cell.first / cell.second).cast<float>());
  if (averaged.empty()) return {};
  return Check(completion::MeshPoints(averaged, options.mesh));
}

// Where in a window a point lies, from its coordinates in the window's
// frame (x right, y into the building, z up; scene_facade.cc): on the back,
// the frame plane (bars and glass), a side or top / bottom reveal, in the
// air of the niche, in front of the facade, on the wall plane around the
// opening, beside or behind the niche.
std::string WindowPart(const sim::Object& window, const Eigen::Vector3f& p) {
  const Eigen::Vector3d l = window.pose.inverse() * p.cast<double>();
  const double w = window.box_size.x() - 0.03, depth = window.box_size.y() - 0.03,
               h = window.box_size.z() - 0.03, recess = window.kind == "roof" ? 0.05 : 0.12;
  const bool inside = std::abs(l.x()) <= w / 2 + kNear && std::abs(l.z()) <= h / 2 + kNear;
  if (l.y() < -kNear) return "front";
  if (l.y() <= kNear && !inside) return "wall_plane";
  if (!inside) return "beside";
  if (l.y() > depth + kNear) return "behind";
  if (l.y() > depth - kNear) return "back";
  if (std::abs(l.y() - recess) < 0.05) return "frame_plane";
  if (std::abs(l.x()) > w / 2 - kNear) return "side_reveal";
  if (std::abs(l.z()) > h / 2 - kNear) return "top_bottom_reveal";
  return "niche_air";
}

// Of `points`, the share farther than 3 cm from `to`, and how those far
// points divide among the window's parts (WindowPart) and distance bands.
nlohmann::json FarPoints(const sim::Object& window, const cloud::Points& points,
                         const cloud::Points& to) {
  const eval::NearestPoints nearest(to);
  std::map<std::string, int> parts, bands;
  int far = 0;
  for (const auto& p : points) {
    const double d = nearest.Distance(p);
    if (d <= kNear) continue;
    ++far;
    ++parts[WindowPart(window, p)];
    ++bands[d <= 0.05 ? "3-5cm" : d <= 0.1 ? "5-10cm" : ">10cm"];
  }
  nlohmann::json out = {{"points", points.size()},
                        {"far_share", points.empty() ? 0.0 : double(far) / points.size()}};
  for (const auto& [part, n] : parts) out["parts"][part] = double(n) / points.size();
  for (const auto& [band, n] : bands) out["bands"][band] = double(n) / points.size();
  return out;
}

// The 2nd-98th percentile extents of `points` along the window's x and z
// (in-plane) axes, metres, next to the true opening.
nlohmann::json Extent(const sim::Object& window, const cloud::Points& points) {
  std::vector<double> xs, zs;
  for (const auto& p : points) {
    const Eigen::Vector3d l = window.pose.inverse() * p.cast<double>();
    xs.push_back(l.x());
    zs.push_back(l.z());
  }
  if (xs.empty()) return {};
  const auto span = [](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    return v[v.size() * 98 / 100] - v[v.size() * 2 / 100];
  };
  return {{"x", span(xs)},
          {"z", span(zs)},
          {"true_x", window.box_size.x() - 0.03},
          {"true_z", window.box_size.z() - 0.03}};
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  const auto map = Check(
      cloud::LabelMap::Load(std::string(PERCEPT_SOURCE_DIR) + "/data/label_maps/sim_facade.txt"));
  const auto& names = map.class_names();
  const sim::FacadeOptions scene_options;

  auto start = Clock::now();
  std::vector<cloud::LabeledCloud> train;
  for (uint64_t seed : args.train) {
    const sim::Scene scene = Check(sim::MakeFacade(scene_options, seed));
    train.push_back(Check(cloud::ApplyLabelMap(ScanScene(scene, seed).cloud, map,
                                               "facade seed " + std::to_string(seed))));
  }
  const double scan_s = Since(start);
  start = Clock::now();
  const amn::Model model =
      Check(amn::Train(train, names, Check(amn::Options::FromParameters(args.amn))));
  const double train_s = Since(start);
  const completion::Options options = Check(completion::Options::FromParameters(args.completion));
  const auto index_of = [&](const std::string& name) {
    return static_cast<int32_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  const int32_t window = index_of("window");

  eval::ConfusionMatrix confusion(names);
  nlohmann::json windows = nlohmann::json::array();
  std::vector<int> true_kind, found_subclass;
  std::map<std::string, int> kinds;
  nlohmann::json seeds = nlohmann::json::array();
  nlohmann::json entity_rows = nlohmann::json::array();
  for (uint64_t seed : args.test) {
    const sim::Scene scene = Check(sim::MakeFacade(scene_options, seed));
    const Scan occluded = ScanScene(scene, seed);
    const Scan full = ScanScene(WithoutTrees(scene), seed);
    const cloud::LabeledCloud truth = Check(cloud::ApplyLabelMap(occluded.cloud, map, "test"));
    start = Clock::now();
    const amn::Labeling labeling = Check(amn::Label(model, occluded.cloud));
    const double label_s = Since(start);
    confusion.Add(truth.labels, labeling.labels);

    start = Clock::now();
    completion::Options scene_options_for_completion = options;
    scene_options_for_completion.viewpoint =
        occluded.cloud.sensor_origin.translation().cast<float>();
    const completion::Result result = Check(completion::Complete(
        occluded.points, labeling.labels, {window, index_of("wall"), index_of("gutter")},
        scene_options_for_completion));
    if (args.diagnose) {
      // The mixed-pixel test (mixed_pixels.h) on the points labeled
      // window against the simulator's artifact flags.
      std::vector<bool> tested(occluded.points.size());
      for (size_t i = 0; i < tested.size(); ++i) tested[i] = labeling.labels[i] == window;
      const std::vector<bool> flagged =
          completion::MixedPixels(occluded.points, *scene_options_for_completion.viewpoint, tested,
                                  {options.mixed_pixel_tolerance, options.mixed_pixel_beams});
      int64_t truly = 0, found = 0, both = 0, labeled = 0;
      for (size_t i = 0; i < tested.size(); ++i) {
        if (!tested[i]) continue;
        const bool is_mixed =
            occluded.artifact[i] == static_cast<int32_t>(sim::Artifact::kMixedPixel);
        ++labeled, truly += is_mixed, found += flagged[i], both += is_mixed && flagged[i];
      }
      std::map<int, int> false_by_artifact;
      for (size_t i = 0; i < tested.size(); ++i) {
        if (tested[i] && flagged[i] &&
            occluded.artifact[i] != static_cast<int32_t>(sim::Artifact::kMixedPixel))
          ++false_by_artifact[occluded.artifact[i]];
      }
      std::cerr << "seed " << seed << " window points " << labeled << " mixed " << truly
                << " flagged " << found << " both " << both << " false by artifact:";
      for (const auto& [a, n] : false_by_artifact) std::cerr << " " << a << ":" << n;
      std::cerr << "\n";
    }
    seeds.push_back({{"seed", seed},
                     {"points", occluded.points.size()},
                     {"label_seconds", label_s},
                     {"complete_seconds", Since(start)},
                     {"stages", result.seconds}});

    // The object most of an entity's points belong to.
    const auto top_instance = [&](const completion::Entity& e) {
      std::map<int32_t, int> instances;
      for (uint32_t i : e.indices) ++instances[occluded.instance[i]];
      int32_t top = -1;
      for (const auto& [instance, n] : instances) {
        if (top < 0 || n > instances[top]) top = instance;
      }
      return std::make_pair(top, static_cast<double>(instances[top]) / e.indices.size());
    };
    const auto object_of = [&](int32_t instance) -> const sim::Object* {
      for (const sim::Object& object : scene.objects) {
        if (object.instance == instance) return &object;
      }
      return nullptr;
    };
    // Every entity's true frame: the window its points mostly belong to.
    std::vector<Eigen::Isometry3d> true_pose;
    for (const auto& e : result.entities) {
      const sim::Object* object = object_of(top_instance(e).first);
      true_pose.push_back(object ? object->pose : Eigen::Isometry3d::Identity());
    }
    if (args.entities) {
      for (const auto& e : result.entities) {
        if (e.label != window) continue;
        cloud::Points pts;
        int deep = 0;
        for (uint32_t i : e.indices) {
          pts.push_back(occluded.points[i]);
          if (occluded.points[i].y() > 0.2f) ++deep;
        }
        const auto [top, purity] = top_instance(e);
        const sim::Object* object = object_of(top);
        std::string kind = "none";
        if (object) kind = object->label == facade::kWindow ? object->kind : "other";
        // Pose error: the reference's true frame moved by the found pose
        // against the entity's true frame.
        double position_error = -1, angle_error = -1;
        Eigen::Vector3d offset = Eigen::Vector3d::Zero();
        for (const auto& proto : result.prototypes) {
          if (proto.label != window || proto.subclass != e.subclass) continue;
          const sim::Object* ref = object_of(top_instance(result.entities[proto.reference]).first);
          if (!ref || !object) continue;
          const Eigen::Isometry3d moved = e.prototype_to_entity.cast<double>() * ref->pose;
          offset = moved.translation() - object->pose.translation();
          position_error = offset.norm();
          // Windows but the tall ones (their transom is off centre) are the
          // same shape turned half about their normal (the frame's y axis).
          angle_error =
              Eigen::AngleAxisd(moved.linear().transpose() * object->pose.linear()).angle();
          if (object->kind != "tall") {
            const Eigen::Matrix3d turned =
                object->pose.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).matrix();
            angle_error = std::min(angle_error,
                                   Eigen::AngleAxisd(moved.linear().transpose() * turned).angle());
          }
        }
        entity_rows.push_back(
            {{"seed", seed},
             {"entity", e.id},
             {"kind", kind},
             {"instance", top},
             {"purity", purity},
             {"points", pts.size()},
             {"deep_share", static_cast<double>(deep) / pts.size()},
             {"box", {e.box.size[0], e.box.size[1], e.box.size[2]}},
             {"box_axes",
              {{e.box.frame.linear()(0, 0), e.box.frame.linear()(1, 0), e.box.frame.linear()(2, 0)},
               {e.box.frame.linear()(0, 2), e.box.frame.linear()(1, 2),
                e.box.frame.linear()(2, 2)}}},
             {"features", completion::EntityFeatures(pts, e.box)},
             {"subclass", e.subclass},
             {"inlier_share", e.inlier_share},
             {"rms", e.match_error},
             {"position_error", position_error},
             {"angle_error", angle_error},
             {"position_offset", {offset.x(), offset.y(), offset.z()}},
             {"true_size", object ? std::vector<double>{object->box_size.x(), object->box_size.z()}
                                  : std::vector<double>{}}});
      }
    }
    for (const sim::Object& object : scene.objects) {
      if (object.label != facade::kWindow) continue;
      // `surface_returns`: the unoccluded scan's returns from the window's
      // surfaces; `unoccluded` also holds its mixed pixels (ranges blended
      // across a depth edge, in the air between the glass, frame and back:
      // a quarter to a third of a window's returns), which are no surface
      // and which no completion should reproduce.
      cloud::Points seen, unoccluded, surface_returns;
      for (size_t i = 0; i < occluded.points.size(); ++i) {
        if (occluded.instance[i] == object.instance) seen.push_back(occluded.points[i]);
      }
      for (size_t i = 0; i < full.points.size(); ++i) {
        if (full.instance[i] != object.instance) continue;
        unoccluded.push_back(full.points[i]);
        if (full.artifact[i] != static_cast<int32_t>(sim::Artifact::kMixedPixel))
          surface_returns.push_back(full.points[i]);
      }
      if (unoccluded.size() < 50) continue;
      const double occlusion = 1 - static_cast<double>(seen.size()) / unoccluded.size();
      const completion::Entity* entity = nullptr;
      for (const auto& e : result.entities) {
        if (e.label != window) continue;
        Eigen::Vector3f centre = Eigen::Vector3f::Zero();
        for (uint32_t i : e.indices) centre += occluded.points[i];
        centre /= static_cast<float>(e.indices.size());
        if (object.Contains(centre.cast<double>(), 0.1)) entity = &e;
      }
      if (entity) {
        // Sub-classes are found per scene, so the true kinds are per scene too.
        const std::string key = std::to_string(seed) + "/" + object.kind;
        kinds.emplace(key, static_cast<int>(kinds.size()));
        true_kind.push_back(kinds[key]);
        found_subclass.push_back(static_cast<int>(seed) * 1000 + entity->subclass);  // Per scene.
      }
      if (occlusion < 0.2 || occlusion > 0.6) continue;
      const cloud::Points surface = TrueSurface(scene, object.instance).Sample(10000, seed);
      nlohmann::json w = {{"seed", seed},
                          {"instance", object.instance},
                          {"kind", object.kind},
                          {"occlusion", occlusion},
                          {"found", entity != nullptr},
                          {"mixed_pixel_share",
                           1 - static_cast<double>(surface_returns.size()) / unoccluded.size()}};
      // Completeness against the surface returns (the acceptance's "true
      // surface"), and against all returns as reported before (suffix
      // _all_returns).
      const auto score = [&](const std::string& suffix, const cloud::Points& result_points) {
        w["completeness" + suffix] = eval::ShareWithin(surface_returns, result_points, kNear);
        w["completeness" + suffix + "_all_returns"] =
            eval::ShareWithin(unoccluded, result_points, kNear);
      };
      score("_observed", seen);
      w["chamfer_observed"] = eval::ChamferDistance(surface_returns, seen);
      w["accuracy_seen"] = eval::ShareWithin(seen, surface, kNear);
      cloud::Points entity_points = seen;
      if (entity) {
        entity_points.clear();
        for (uint32_t i : entity->indices) entity_points.push_back(occluded.points[i]);
      }
      w["accuracy_entity_points"] = eval::ShareWithin(entity_points, surface, kNear);
      const cloud::Points interpolated =
          completion::FillHolesLinearly(entity_points, args.baseline_cell);
      score("_interpolated", interpolated);
      w["accuracy_interpolated"] = eval::ShareWithin(interpolated, surface, kNear);
      w["chamfer_interpolated"] = eval::ChamferDistance(surface_returns, interpolated);
      if (entity) {
        const cloud::Points mesh = result.meshes[entity->id].Sample(10000, seed);
        score("", mesh);
        w["accuracy"] = eval::ShareWithin(mesh, surface, kNear);
        w["chamfer_completed"] = eval::ChamferDistance(surface_returns, mesh);
        const cloud::Points oracle =
            TruePoseMesh(result, *entity, true_pose, occluded.points, options).Sample(10000, seed);
        score("_true_pose", oracle);
        w["accuracy_true_pose"] = eval::ShareWithin(oracle, surface, kNear);
        if (args.diagnose) {
          cloud::Points placed;
          for (const auto& proto : result.prototypes) {
            if (proto.label != window || proto.subclass != entity->subclass) continue;
            for (const auto& p : proto.points) placed.push_back(entity->prototype_to_entity * p);
          }
          w["diagnosis"] = {{"mesh_vs_truth", FarPoints(object, mesh, surface)},
                            {"prototype_vs_truth", FarPoints(object, placed, surface)},
                            {"entity_vs_truth", FarPoints(object, entity_points, surface)},
                            {"truth_vs_mesh", FarPoints(object, surface_returns, mesh)},
                            {"truth_vs_prototype", FarPoints(object, surface_returns, placed)},
                            {"oracle_vs_truth", FarPoints(object, oracle, surface)},
                            {"truth_vs_oracle", FarPoints(object, surface_returns, oracle)},
                            {"mesh_extent", Extent(object, mesh)},
                            {"entity_extent", Extent(object, entity_points)},
                            {"subclass", entity->subclass},
                            {"inlier_share", entity->inlier_share}};
        }
      } else {
        score("", seen);
        w["accuracy"] = 0.0;
        w["chamfer_completed"] = w["chamfer_observed"];
        score("_true_pose", seen);
        w["accuracy_true_pose"] = 0.0;
      }
      windows.push_back(w);
    }
  }
  // Accuracy on the paper's three classes (points whose truth is one of them).
  const std::vector<int32_t> paper = {index_of("wall"), window, index_of("gutter")};
  int64_t right = 0, total = 0;
  for (int32_t t : paper) {
    for (int32_t p = 0; p < confusion.num_classes(); ++p) {
      const int64_t n = confusion.count(t, p);
      total += n;
      if (p == t) right += n;
    }
  }
  const auto mean = [&](const char* key) {
    double sum = 0;
    for (const auto& w : windows) sum += w[key].get<double>();
    return windows.empty() ? 0.0 : sum / windows.size();
  };
  nlohmann::json out = {
      {"train_seeds", args.train},
      {"test_seeds", args.test},
      {"seconds", {{"scan_train", scan_s}, {"train", train_s}}},
      {"reduction_ratio", model.training().reduction_ratio},
      {"labeling", confusion.ToJson()},
      {"wall_window_gutter_accuracy", total ? static_cast<double>(right) / total : 0.0},
      {"occluded_windows", windows},
      {"mean_completeness", mean("completeness")},
      {"mean_accuracy", mean("accuracy")},
      {"baseline_cell", args.baseline_cell},
      {"mean_completeness_interpolated", mean("completeness_interpolated")},
      {"mean_accuracy_interpolated", mean("accuracy_interpolated")},
      {"mean_completeness_observed", mean("completeness_observed")},
      {"mean_completeness_all_returns", mean("completeness_all_returns")},
      {"mean_completeness_interpolated_all_returns", mean("completeness_interpolated_all_returns")},
      {"mean_completeness_observed_all_returns", mean("completeness_observed_all_returns")},
      {"mean_mixed_pixel_share", mean("mixed_pixel_share")},
      {"mean_completeness_true_pose", mean("completeness_true_pose")},
      {"mean_accuracy_true_pose", mean("accuracy_true_pose")},
      {"subclass_adjusted_rand", eval::AdjustedRandIndex(true_kind, found_subclass).value_or(0.0)},
      {"windows_matched", true_kind.size()},
      {"scenes", seeds}};
  if (args.entities) out["entities"] = entity_rows;
  std::cout << out.dump(2) << "\n";
  return 0;
}
