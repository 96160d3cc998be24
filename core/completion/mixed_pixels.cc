#include "core/completion/mixed_pixels.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/completion/beams.h"

namespace percept::completion {
double MedianBeamAngle(const pcl::KdTreeFLANN<pcl::PointXYZ>& tree,
                       const pcl::PointCloud<pcl::PointXYZ>& directions,
                       const std::vector<size_t>& slots) {
  const size_t stride = std::max<size_t>(1, slots.size() / 1000);
  std::vector<float> nearest;
  pcl::Indices index(2);
  std::vector<float> squared(2);
  for (size_t k = 0; k < slots.size(); k += stride) {
    if (tree.nearestKSearch(directions[slots[k]], 2, index, squared) == 2 && squared[1] > 0)
      nearest.push_back(squared[1]);
  }
  if (nearest.empty()) return 0;
  std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
  return std::sqrt(static_cast<double>(nearest[nearest.size() / 2]));
}

std::vector<bool> MixedPixels(const cloud::Points& points, const Eigen::Vector3f& viewpoint,
                              const std::vector<bool>& tested, const MixedPixelOptions& options) {
  std::vector<bool> mixed(points.size(), false);
  auto directions = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  std::vector<float> range;
  std::vector<size_t> slot_of(points.size(), SIZE_MAX), queries;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f d = points[i] - viewpoint;
    const float r = d.norm();
    if (!points[i].allFinite() || !(r > 0)) continue;
    slot_of[i] = directions->size();
    const Eigen::Vector3f u = d / r;
    directions->push_back(pcl::PointXYZ(u.x(), u.y(), u.z()));
    range.push_back(r);
    if (tested.empty() || tested[i]) queries.push_back(i);
  }
  if (directions->size() < 3 || queries.empty()) return mixed;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(directions);
  std::vector<size_t> query_slots;
  for (size_t i : queries) query_slots.push_back(slot_of[i]);
  const double radius = options.beams * MedianBeamAngle(tree, *directions, query_slots);
  if (!(radius > 0)) return mixed;
  const float tolerance = static_cast<float>(options.tolerance);
  pcl::Indices near;
  std::vector<float> squared;
  for (size_t i : queries) {
    const size_t s = slot_of[i];
    tree.radiusSearch((*directions)[s], radius, near, squared);
    bool nearer = false, farther = false, same = false;
    for (int j : near) {
      if (static_cast<size_t>(j) == s) continue;
      const float step = range[j] - range[s];
      same |= std::abs(step) <= tolerance;
      nearer |= step < -tolerance;
      farther |= step > tolerance;
    }
    mixed[i] = nearer && farther && !same;
  }
  return mixed;
}

}  // namespace percept::completion
