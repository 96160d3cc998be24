// percept_kitchen_eval: the kitchen CRF paper's Table IV on simulated
// kitchens (core/sim, several registered laser scans each; sim_kitchens.h),
// fixture and hinge scores, the multi-LoD vs plain RANSAC planar
// decomposition on a ~1 M-point scan and the whole map's time. Prints one
// JSON object (for docs/benchmarks/kitchen.sh) and the tables on stderr.
//
//   percept_kitchen_eval [--train N] [--test M] [--no-speed] [--model-in FILE]
//                        [--model-out FILE] [--images DIR] [--real DIR] [--map-out DIR]
//
// --model-in skips training; --test 0 skips the test kitchens.
//
// Training kitchens use seeds 1..N, test kitchens seeds 1001..1000+M; the
// training, mapping and scoring are core/kitchen/evaluation.h's, the same as
// `percept eval kitchen`'s. Real scans are put in the world frame by
// core/kitchen/world_frame.h.
#include <pcl/console/print.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "clients/cli/render.h"
#include "core/cloud/io.h"
#include "core/eval/confusion.h"
#include "core/kitchen/evaluation.h"
#include "core/kitchen/map_export.h"
#include "core/kitchen/semantic_map.h"
#include "core/kitchen/world_frame.h"

namespace percept::kitchen {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Per-point classes of a map for the renderer.
render::Classes MapColours(const SemanticMap& map) { return {map.point_labels, MapClasses()}; }

absl::Status Picture(const cloud::Points& points, const SemanticMap& map, const std::string& path) {
  const render::Classes classes = MapColours(map);
  auto image = render::Render(points, &classes);
  if (!image.ok()) return image.status();
  return render::WritePng(*image, path);
}

nlohmann::json RealScan(const KitchenModel& model, const std::string& path,
                        const std::string& png) {
  nlohmann::json j{{"file", path}};
  auto cloud = cloud::ReadCloud(path);
  if (!cloud.ok()) return {{"file", path}, {"error", std::string(cloud.status().message())}};
  const cloud::Points raw = *cloud::ReadPoints(*cloud);
  auto frame = EstimateWorldFrame(raw);
  if (!frame.ok()) return {{"file", path}, {"error", std::string(frame.status().message())}};
  j["world_frame"] = frame->Describe();
  const cloud::Points points = ToWorldFrame(raw, *frame);
  j["spacing_m"] = PointSpacing(points);
  const auto t = Clock::now();
  auto map = BuildMap(model, points);
  if (!map.ok()) return {{"file", path}, {"error", std::string(map.status().message())}};
  j["seconds"] = Since(t);
  j["points"] = points.size();
  std::map<std::string, int> regions, labeled_points;
  for (const MapRegion& m : map->regions) {
    ++regions[m.label.empty() ? "unlabeled" : m.label];
    labeled_points[m.label.empty() ? "unlabeled" : m.label] +=
        static_cast<int>(m.region.points.size());
  }
  // The largest horizontal region and its label (the table of a tabletop view).
  const MapRegion* largest = nullptr;
  for (const MapRegion& m : map->regions) {
    if (m.region.orientation == Orientation::kHorizontal &&
        (!largest || m.region.points.size() > largest->region.points.size()))
      largest = &m;
  }
  if (largest) {
    j["largest_horizontal"] = {{"label", largest->label},
                               {"points", largest->region.points.size()},
                               {"height", largest->geometry.centroid.z()}};
  }
  j["regions"] = regions;
  j["region_points"] = labeled_points;
  j["planes"] = map->planes.planes.size();
  nlohmann::json vplanes = nlohmann::json::array();
  for (const Plane& p : map->planes.planes) {
    if (p.orientation == Orientation::kVertical) vplanes.push_back(p.inliers.size());
  }
  j["vertical_plane_inliers"] = vplanes;
  nlohmann::json detail = nlohmann::json::array();
  for (const MapRegion& m : map->regions) {
    const auto& g = m.geometry;
    detail.push_back({{"label", m.label},
                      {"points", m.region.points.size()},
                      {"plane", m.region.plane},
                      {"vertical", m.region.orientation == Orientation::kVertical},
                      {"z", {g.z_min, g.z_max}},
                      {"size", {g.Width(), g.Height()}},
                      {"leaf", m.region.leaf}});
  }
  j["region_detail"] = detail;
  j["warnings"] = map->warnings;
  if (!png.empty()) {
    if (auto s = Picture(points, *map, png); !s.ok())
      j["picture_error"] = std::string(s.message());
    else
      j["picture"] = png;
  }
  return j;
}

int Main(int argc, char** argv) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  int train = 8, test = 6;
  bool speed = true;
  std::string model_in, model_out, images, real, map_out;
  std::map<std::string, std::string> real_params;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--train" && i + 1 < argc)
      train = std::atoi(argv[++i]);
    else if (a == "--test" && i + 1 < argc)
      test = std::atoi(argv[++i]);
    else if (a == "--no-speed")
      speed = false;
    else if (a == "--model-in" && i + 1 < argc)
      model_in = argv[++i];
    else if (a == "--model-out" && i + 1 < argc)
      model_out = argv[++i];
    else if (a == "--images" && i + 1 < argc)
      images = argv[++i];
    else if (a == "--real" && i + 1 < argc)
      real = argv[++i];
    else if (a == "--real-param" && i + 1 < argc) {
      const std::string kv = argv[++i];
      const auto eq = kv.find('=');
      real_params[kv.substr(0, eq)] = eq == std::string::npos ? "" : kv.substr(eq + 1);
    } else if (a == "--map-out" && i + 1 < argc)
      map_out = argv[++i];
    else {
      std::cerr
          << "usage: percept_kitchen_eval [--train N] [--test M] [--no-speed] [--model-in FILE] "
             "[--model-out FILE] [--images DIR] [--real SHARED_DATA_DIR] [--map-out DIR]\n";
      return 2;
    }
  }
  nlohmann::json out;
  SimulatedEvalOptions eval;
  eval.train = train;
  eval.test = std::max(test, 1);
  if (auto st = eval.Validate(); !st.ok()) {
    std::cerr << st << "\n";
    return 2;
  }
  auto t = Clock::now();
  auto model = [&]() -> absl::StatusOr<KitchenModel> {
    if (model_in.empty()) return TrainOnSimulatedKitchens(eval);
    std::ifstream in(model_in, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    v1::KitchenCrfParams p;
    if (!p.ParseFromString(bytes.str())) return absl::InvalidArgumentError("bad --model-in");
    return KitchenModel::FromProto(p);
  }();
  if (!model.ok()) {
    std::cerr << model.status() << "\n";
    return 1;
  }
  out["training"] = {{"scans", train},
                     {"first_seed", eval.first_train_seed},
                     {"regions", model->training_regions},
                     {"seconds", Since(t)}};
  if (!model_out.empty()) {
    v1::KitchenCrfParams p;
    model->ToProto(&p);
    std::ofstream(model_out, std::ios::binary) << p.SerializeAsString();
  }
  auto observe = [&](int k, const KitchenScan&, const TrainingScan& data, const SemanticMap& map) {
    if (k != 0) return;
    if (!images.empty()) {
      (void)Picture(data.points, map, images + "/kitchen_map.png");
      SemanticMap truth = map;
      truth.point_labels = data.classes;
      (void)Picture(data.points, truth, images + "/kitchen_truth.png");
    }
    if (!map_out.empty()) {
      v1::SemanticMap proto;
      ToProto(map, data.points, &proto);
      if (auto st = WriteMap(proto, MapClasses(), map_out); !st.ok()) std::cerr << st << "\n";
    }
  };
  if (test > 0) {
    auto scores = EvaluateOnSimulatedKitchens(*model, eval, observe);
    if (!scores.ok()) {
      std::cerr << scores.status() << "\n";
      return 1;
    }
    out["test"] = ScoresJson(*scores);
    out["test"]["first_seed"] = eval.first_test_seed;
    std::cerr << ScoresText(*scores);
  }
  if (speed) {
    auto scan = SimulateKitchen(2001);
    auto points = *cloud::ReadPoints(scan->cloud);
    const PlaneOptions o;
    auto lod = DecomposePlanes(points, o);
    auto ransac = DecomposePlanesRansac(points, o);
    t = Clock::now();
    auto map = BuildMap(*model, points);
    const double map_seconds = Since(t);
    const auto a = MatchPlanes(*lod, *ransac, 5000), b = MatchPlanes(*ransac, *lod, 5000);
    out["speed"] = {{"points", points.size()},
                    {"multi_lod_seconds", lod->seconds},
                    {"multi_lod_planes", lod->planes.size()},
                    {"multi_lod_iterations", lod->iterations},
                    {"ransac_seconds", ransac->seconds},
                    {"ransac_planes", ransac->planes.size()},
                    {"speedup", ransac->seconds / lod->seconds},
                    {"lod_planes_in_ransac", {{"matched", a.matched}, {"compared", a.compared}}},
                    {"ransac_planes_in_lod", {{"matched", b.matched}, {"compared", b.compared}}},
                    {"map_seconds", map_seconds},
                    {"map_stages", map->seconds}};
  }
  if (!real.empty()) {
    if (!real_params.empty()) {
      auto p = model->options().ToParameters();
      for (const auto& [k, v] : real_params) p[k] = v;
      auto o = MapOptions::FromParameters(p);
      if (!o.ok()) {
        std::cerr << o.status() << "\n";
        return 2;
      }
      model = KitchenModel(model->horizontal(), model->vertical(), model->furniture(), *o);
    }
    out["real"] = nlohmann::json::array();
    out["real"].push_back(RealScan(*model, real + "/tabletop/table_scene_lms400_downsampled.pcd",
                                   images.empty() ? "" : images + "/kitchen_real_table.png"));
    for (const char* f : {"room_scan1", "room_scan2"}) {
      out["real"].push_back(RealScan(*model, real + "/scans/" + f + ".pcd",
                                     images.empty() ? "" : images + "/kitchen_real_" + f + ".png"));
    }
  }
  std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace
}  // namespace percept::kitchen

int main(int argc, char** argv) { return percept::kitchen::Main(argc, argv); }
