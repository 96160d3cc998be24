// percept_localize_real: the cascade paper's matching (section V-B) and
// match quality (V-C) on real data: scan001.3d registered onto scan000.3d
// (3DTK sample scans of a tilting laser, in the world frame of their
// .pose files, which are only a starting guess) by our ICP with a
// shrinking correspondence limit, and D = mu + 3 sigma of the neural-gas
// samples of the two scans before and after. Prints one JSON object.
//
//   percept_localize_real SHARED_DATA_DIR [ITERATIONS MAX_M MIN_M POSE_MODE]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <numbers>
#include <tuple>

#include <nlohmann/json.hpp>
#define PCL_NO_PRECOMPILE
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include "core/cloud/io.h"
#include "core/localize/icp.h"
#include "core/localize/match_quality.h"

namespace percept::localize {
namespace {

// mode 0 (default): the pose files as core/cloud's reader reads them
// (3DTK's degrees; the initial overlap within 0.2 m is 77 %, against 11 %
// were the angles read as radians); 1: no poses; 2: that rotation transposed.
cloud::Points WorldPoints(const cloud::PointCloud& c, double voxel, int mode = 0) {
  auto points = cloud::ReadPoints(c);
  Eigen::Isometry3d origin = c.sensor_origin;
  if (mode == 1) origin = Eigen::Isometry3d::Identity();
  if (mode == 2) origin.linear() = Eigen::Matrix3d(origin.linear().transpose());
  std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3d, int>> cells;
  for (const auto& p : *points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d w = origin * p.cast<double>();
    auto [it, added] = cells.try_emplace(
        {static_cast<int>(std::floor(w.x() / voxel)), static_cast<int>(std::floor(w.y() / voxel)),
         static_cast<int>(std::floor(w.z() / voxel))},
        Eigen::Vector3d::Zero(), 0);
    it->second.first += w;
    ++it->second.second;
  }
  cloud::Points out;
  for (const auto& [key, cell] : cells) out.push_back((cell.first / cell.second).cast<float>());
  return out;
}

int Run(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: percept_localize_real SHARED_DATA_DIR\n";
    return 2;
  }
  const std::string dir = std::string(argv[1]) + "/scans/";
  auto a = cloud::ReadCloud(dir + "scan000.3d");
  auto b = cloud::ReadCloud(dir + "scan001.3d");
  if (!a.ok() || !b.ok()) {
    std::cerr << (a.ok() ? b.status() : a.status()) << "\n";
    return 1;
  }
  const int mode = argc > 5 ? std::atoi(argv[5]) : 0;
  const cloud::Points target = WorldPoints(*a, 0.05, mode), source = WorldPoints(*b, 0.05, mode);
  {
    IcpOptions probe;
    probe.iterations = 1;
    probe.max_distance = probe.min_distance = 0.2;
    auto p = Icp(source, target, Eigen::Isometry3d::Identity(), probe);
    if (p.ok()) std::cerr << "initial share within 0.2 m: " << p->fitness << "\n";
  }
  nlohmann::json out = {{"scan000_points", a->size()},
                        {"scan001_points", b->size()},
                        {"voxel_m", 0.05},
                        {"target_voxels", target.size()},
                        {"source_voxels", source.size()}};
  NeuralGasOptions gas;
  auto before = EvaluateMatch(source, target, gas);
  IcpOptions o;
  o.iterations = argc > 2 ? std::atoi(argv[2]) : 100;
  o.max_distance = argc > 3 ? std::atof(argv[3]) : 0.5;
  o.min_distance = argc > 4 ? std::atof(argv[4]) : 0.1;
  o.shrink = 0.9;
  o.tolerance = 1e-4;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = Icp(source, target, Eigen::Isometry3d::Identity(), o);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.ok()) {
    std::cerr << r.status() << "\n";
    return 1;
  }
  cloud::Points registered;
  for (const auto& p : source) registered.push_back((r->pose * p.cast<double>()).cast<float>());
  // D over the overlap: the points of each scan within 0.5 m of the other
  // (the paper scores object matches; whole scenes are mostly disjoint).
  const auto overlap = [](const cloud::Points& from, const cloud::Points& to) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : to) cloud->push_back({p.x(), p.y(), p.z()});
    pcl::KdTreeFLANN<pcl::PointXYZ> tree(false);
    tree.setInputCloud(cloud);
    std::vector<int> i(1);
    std::vector<float> d(1);
    cloud::Points out;
    for (const auto& p : from)
      if (tree.nearestKSearch(pcl::PointXYZ(p.x(), p.y(), p.z()), 1, i, d) == 1 && d[0] < 0.25)
        out.push_back(p);
    return out;
  };
  auto after = EvaluateMatch(overlap(registered, target), overlap(target, registered), gas);
  before = EvaluateMatch(overlap(source, target), overlap(target, source), gas);
  out["poses"] = mode == 0 ? "pose files" : mode == 1 ? "none" : "rotation transposed";
  out["icp"] = {{"converged", r->converged},
                {"final_limit_m", o.min_distance},
                {"iterations", r->iterations},
                {"pairs", r->pairs},
                {"fitness", r->fitness},
                {"rms_m", r->rms},
                {"seconds", seconds},
                {"correction_translation_m", r->pose.translation().norm()},
                {"correction_rotation_deg",
                 Eigen::AngleAxisd(r->pose.linear()).angle() * 180 / std::numbers::pi}};
  if (before.ok() && after.ok())
    out["d"] = {{"before_m", before->d},
                {"after_m", after->d},
                {"mu_after_m", after->mu},
                {"sigma_after_m", after->sigma},
                {"near_share_after", after->near_share}};
  std::cout << out.dump(1) << "\n";
  return 0;
}

}  // namespace
}  // namespace percept::localize

int main(int argc, char** argv) { return percept::localize::Run(argc, argv); }
