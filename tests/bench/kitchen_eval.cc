// percept_kitchen_eval: the kitchen CRF paper's Table IV on simulated
// kitchens (core/sim, several registered laser scans each; sim_kitchens.h),
// fixture and hinge scores, the multi-LoD vs plain RANSAC planar
// decomposition on a ~1 M-point scan and the whole map's time. Prints one
// JSON object (for docs/benchmarks/kitchen.sh) and the tables on stderr.
//
//   percept_kitchen_eval [--train N] [--test M] [--no-speed] [--model-out FILE]
//
// Training kitchens use seeds 1..N, test kitchens seeds 1001..1000+M.
// Items are the grown regions; an item's truth is the majority class of its
// points. Fixtures match a ground-truth fixture of the same kind within 5 cm
// (recall over the fixtures with at least 10 scan points); hinges are scored
// for ground-truth doors whose region the map labels a door (cupboard or
// appliance) with a hinge.
#include <pcl/console/print.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <string>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "clients/cli/render.h"
#include "core/cloud/io.h"
#include "core/eval/confusion.h"
#include "core/kitchen/map_export.h"
#include "core/kitchen/semantic_map.h"
#include "tests/core/kitchen/sim_kitchens.h"

namespace percept::kitchen {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int IndexIn(const std::vector<std::string>& v, const std::string& s) {
  auto it = std::find(v.begin(), v.end(), s);
  return it == v.end() ? -1 : static_cast<int>(it - v.begin());
}

nlohmann::json Table(const eval::ConfusionMatrix& m) {
  nlohmann::json j = m.ToJson();
  double p = 0, r = 0, f = 0;
  int n = 0;
  for (int k = 0; k < m.num_classes(); ++k) {
    const auto s = m.Scores(k);
    if (s.support == 0) continue;
    p += s.precision;
    r += s.recall;
    f += s.f1;
    ++n;
  }
  j["macro_precision"] = n ? p / n : 0;
  j["macro_recall"] = n ? r / n : 0;
  j["macro_f1_mean"] = n ? f / n : 0;
  j["item_accuracy"] = m.OverallAccuracy();
  j["items"] = m.total();
  return j;
}

struct Scores {
  eval::ConfusionMatrix horizontal{HorizontalLabels()}, vertical{VerticalLabels()},
      furniture{FurnitureLabels()};
  int fixtures_found = 0, fixtures_correct = 0, fixtures_truth = 0, fixtures_recalled = 0;
  int handles_truth = 0, handles_recalled = 0, knobs_truth = 0, knobs_recalled = 0;
  int handles_found = 0, handles_correct = 0, knobs_found = 0, knobs_correct = 0;
  int doors_truth = 0, doors_scored = 0, side_right = 0, axis_within = 0;
  double axis_error_sum = 0;
  std::vector<std::string> warnings;
  double map_seconds = 0;
  int scans = 0;
};

void ScoreScan(const testing::KitchenScan& scan, const TrainingScan& data, const SemanticMap& map,
               Scores* s) {
  const auto instance = *cloud::ReadIntField(scan.cloud, "instance");
  // Items.
  for (const MapRegion& m : map.regions) {
    const int c = MajorityClass(m.region, data.classes);
    const std::string truth = c >= 0 ? MapClasses()[c] : "";
    if (m.region.orientation == Orientation::kHorizontal) {
      const int t = IndexIn(HorizontalLabels(), truth);
      if (t >= 0) s->horizontal.Add(t, IndexIn(HorizontalLabels(), m.label));
      continue;
    }
    const bool furniture_truth = IndexIn(FurnitureLabels(), truth) >= 0;
    const int t = truth == "wall" ? 0 : furniture_truth ? 1 : -1;
    const std::string level1 = m.level == Level::kFurniture ? "furniture" : m.label;
    if (t >= 0) s->vertical.Add(t, IndexIn(VerticalLabels(), level1));
    if (furniture_truth && m.level == Level::kFurniture)
      s->furniture.Add(IndexIn(FurnitureLabels(), truth), IndexIn(FurnitureLabels(), m.label));
  }
  // Fixtures: visible ground truth (>= 10 points of the fixture's instance).
  std::map<int, int> points_of;
  for (int32_t id : instance) ++points_of[id];
  std::vector<const sim::Fixture*> visible;
  for (const auto& f : scan.scene.fixtures) {
    if (points_of[f.instance] >= 10) visible.push_back(&f);
  }
  std::set<const sim::Fixture*> recalled;
  for (const DetectedFixture& d : map.fixtures) {
    const bool handle = d.kind == DetectedFixture::Kind::kHandle;
    const sim::Fixture* best = nullptr;
    double best_d = 0.05;
    for (const auto* f : visible) {
      if ((f->kind == sim::Fixture::Kind::kHandle) != handle) continue;
      const double dist = (f->position.cast<float>() - d.position).norm();
      if (dist < best_d) {
        best_d = dist;
        best = f;
      }
    }
    ++s->fixtures_found;
    (handle ? s->handles_found : s->knobs_found)++;
    if (best) {
      ++s->fixtures_correct;
      (handle ? s->handles_correct : s->knobs_correct)++;
      recalled.insert(best);
    }
  }
  for (const auto* f : visible) {
    const bool handle = f->kind == sim::Fixture::Kind::kHandle;
    ++s->fixtures_truth;
    (handle ? s->handles_truth : s->knobs_truth)++;
    if (recalled.count(f)) {
      ++s->fixtures_recalled;
      (handle ? s->handles_recalled : s->knobs_recalled)++;
    }
  }
  // Hinges: per ground-truth door, the region whose points are mostly its.
  for (const auto& h : scan.scene.hinges) {
    if (points_of[h.door] < 100) continue;
    ++s->doors_truth;
    const MapRegion* best = nullptr;
    size_t best_count = 0;
    for (const MapRegion& m : map.regions) {
      size_t count = 0;
      for (uint32_t i : m.region.points) count += instance[i] == h.door;
      if (count > best_count && count * 2 > m.region.points.size()) {
        best_count = count;
        best = &m;
      }
    }
    if (!best || best->hinge < 0) continue;
    const DetectedHinge& d = map.hinges[best->hinge];
    ++s->doors_scored;
    s->side_right += d.side == h.side;
    // Distance of the true axis point to the detected axis line.
    const Eigen::Vector3f gp = h.point.cast<float>();
    const Eigen::Vector3f off = gp - d.point;
    const float dist = (off - d.axis * d.axis.dot(off)).norm();
    const bool parallel = std::abs(d.axis.dot(h.axis.cast<float>())) > 0.99f;
    s->axis_error_sum += dist;
    s->axis_within += parallel && dist <= 0.03f;
  }
  for (const auto& w : map.warnings) s->warnings.push_back(w);
}

nlohmann::json Report(const Scores& s) {
  auto share = [](int a, int b) { return b ? static_cast<double>(a) / b : 0.0; };
  nlohmann::json j;
  j["horizontal"] = Table(s.horizontal);
  j["vertical"] = Table(s.vertical);
  j["furniture"] = Table(s.furniture);
  j["fixtures"] = {{"precision", share(s.fixtures_correct, s.fixtures_found)},
                   {"recall", share(s.fixtures_recalled, s.fixtures_truth)},
                   {"found", s.fixtures_found},
                   {"truth", s.fixtures_truth},
                   {"handle_precision", share(s.handles_correct, s.handles_found)},
                   {"handle_recall", share(s.handles_recalled, s.handles_truth)},
                   {"knob_precision", share(s.knobs_correct, s.knobs_found)},
                   {"knob_recall", share(s.knobs_recalled, s.knobs_truth)}};
  j["hinges"] = {{"doors", s.doors_truth},
                 {"scored", s.doors_scored},
                 {"side_right", share(s.side_right, s.doors_scored)},
                 {"axis_within_3cm", share(s.axis_within, s.doors_scored)},
                 {"mean_axis_error_m", s.doors_scored ? s.axis_error_sum / s.doors_scored : 0.0}};
  j["warnings"] = s.warnings;
  j["scans"] = s.scans;
  j["mean_map_seconds"] = s.scans ? s.map_seconds / s.scans : 0.0;
  return j;
}

// Per-point classes of a map for the renderer.
render::Classes MapColours(const SemanticMap& map) { return {map.point_labels, MapClasses()}; }

absl::Status Picture(const cloud::Points& points, const SemanticMap& map, const std::string& path) {
  const render::Classes classes = MapColours(map);
  auto image = render::Render(points, &classes);
  if (!image.ok()) return image.status();
  return render::WritePng(*image, path);
}

// The paper's world frame for a real scan: Z up, the origin on the floor.
// `level`: the scan is in its sensor frame; rotate the largest plane's
// normal onto +Z first (a tabletop view). Then z is shifted so that the
// lowest 0.5 % of the points lie below 0.
cloud::Points ToWorldFrame(cloud::Points points, bool level) {
  if (level) {
    PlaneOptions o;
    o.orientation_tolerance_deg = 44.9;
    o.min_plane_points = 200;
    o.rounds = 1;
    auto d = DecomposePlanes(points, o);
    if (d.ok() && !d->planes.empty()) {
      const auto largest = std::max_element(
          d->planes.begin(), d->planes.end(),
          [](const Plane& a, const Plane& b) { return a.inliers.size() < b.inliers.size(); });
      // The plane's unsnapped normal: PCA of its inliers.
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (uint32_t i : largest->inliers) mean += points[i].cast<double>();
      mean /= static_cast<double>(largest->inliers.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (uint32_t i : largest->inliers) {
        const Eigen::Vector3d q = points[i].cast<double>() - mean;
        cov += q * q.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      Eigen::Vector3d n = eig.eigenvectors().col(0);
      // Up is the side the sensor (the origin) is on.
      if (n.dot(-mean) < 0) n = -n;
      const Eigen::Matrix3f r = Eigen::Quaterniond::FromTwoVectors(n, Eigen::Vector3d::UnitZ())
                                    .toRotationMatrix()
                                    .cast<float>();
      for (auto& p : points) p = r * p;
    }
  }
  std::vector<float> z;
  for (const auto& p : points) {
    if (p.allFinite()) z.push_back(p.z());
  }
  if (z.empty()) return points;
  std::nth_element(z.begin(), z.begin() + z.size() / 200, z.end());
  const float floor = z[z.size() / 200];
  for (auto& p : points) p.z() -= floor;
  return points;
}

nlohmann::json RealScan(const KitchenModel& model, const std::string& path, bool level,
                        const std::string& png) {
  nlohmann::json j{{"file", path}};
  auto cloud = cloud::ReadCloud(path);
  if (!cloud.ok()) return {{"file", path}, {"error", std::string(cloud.status().message())}};
  const cloud::Points points = ToWorldFrame(*cloud::ReadPoints(*cloud), level);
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
  std::string model_out, images, real, map_out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--train" && i + 1 < argc)
      train = std::atoi(argv[++i]);
    else if (a == "--test" && i + 1 < argc)
      test = std::atoi(argv[++i]);
    else if (a == "--no-speed")
      speed = false;
    else if (a == "--model-out" && i + 1 < argc)
      model_out = argv[++i];
    else if (a == "--images" && i + 1 < argc)
      images = argv[++i];
    else if (a == "--real" && i + 1 < argc)
      real = argv[++i];
    else if (a == "--map-out" && i + 1 < argc)
      map_out = argv[++i];
    else {
      std::cerr
          << "usage: percept_kitchen_eval [--train N] [--test M] [--no-speed] [--model-out FILE] "
             "[--images DIR] [--real SHARED_DATA_DIR] [--map-out DIR]\n";
      return 2;
    }
  }
  nlohmann::json out;
  std::vector<TrainingScan> training;
  auto t = Clock::now();
  for (int k = 1; k <= train; ++k) {
    auto scan = testing::SimulateKitchen(k);
    if (!scan.ok()) {
      std::cerr << scan.status() << "\n";
      return 1;
    }
    training.push_back(*testing::ToTrainingScan(*scan, "seed " + std::to_string(k)));
  }
  const double simulate_seconds = Since(t);
  t = Clock::now();
  auto model = TrainModel(training, MapOptions{});
  if (!model.ok()) {
    std::cerr << model.status() << "\n";
    return 1;
  }
  out["training"] = {{"scans", train},
                     {"regions", model->training_regions},
                     {"seconds", Since(t)},
                     {"simulate_seconds", simulate_seconds},
                     {"mean_points", training.empty() ? 0 : training[0].points.size()}};
  training.clear();
  if (!model_out.empty()) {
    v1::KitchenCrfParams p;
    model->ToProto(&p);
    std::ofstream(model_out, std::ios::binary) << p.SerializeAsString();
  }
  Scores scores;
  for (int k = 0; k < test; ++k) {
    const uint64_t seed = 1001 + k;
    auto scan = testing::SimulateKitchen(seed);
    if (!scan.ok()) return 1;
    auto data = testing::ToTrainingScan(*scan, "seed " + std::to_string(seed));
    t = Clock::now();
    auto map = BuildMap(*model, data->points);
    if (!map.ok()) {
      std::cerr << map.status() << "\n";
      return 1;
    }
    scores.map_seconds += Since(t);
    ++scores.scans;
    if (k == 0 && !images.empty()) {
      (void)Picture(data->points, *map, images + "/kitchen_map.png");
      SemanticMap truth = *map;
      truth.point_labels = data->classes;
      (void)Picture(data->points, truth, images + "/kitchen_truth.png");
    }
    if (k == 0 && !map_out.empty()) {
      v1::SemanticMap proto;
      ToProto(*map, data->points, &proto);
      if (auto s = WriteMap(proto, MapClasses(), map_out); !s.ok()) std::cerr << s << "\n";
    }
    ScoreScan(*scan, *data, *map, &scores);
  }
  out["test"] = Report(scores);
  std::cerr << "horizontal\n"
            << scores.horizontal.ToTable() << "vertical\n"
            << scores.vertical.ToTable() << "furniture\n"
            << scores.furniture.ToTable();
  if (speed) {
    auto scan = testing::SimulateKitchen(2001);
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
    out["real"] = nlohmann::json::array();
    out["real"].push_back(RealScan(*model, real + "/tabletop/table_scene_lms400_downsampled.pcd",
                                   true, images.empty() ? "" : images + "/kitchen_real_table.png"));
    for (const char* f : {"room_scan1", "room_scan2"}) {
      out["real"].push_back(RealScan(*model, real + "/scans/" + f + ".pcd", false,
                                     images.empty() ? "" : images + "/kitchen_real_" + f + ".png"));
    }
  }
  std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace
}  // namespace percept::kitchen

int main(int argc, char** argv) { return percept::kitchen::Main(argc, argv); }
