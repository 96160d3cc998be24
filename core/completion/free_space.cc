#include "core/completion/free_space.h"

#include <algorithm>
#include <cmath>

#include "core/base/parallel.h"
#include "core/completion/beams.h"

namespace percept::completion {

struct FreeSpace::Impl {
  Eigen::Vector3f viewpoint;
  float margin = 0;
  float beam_radius = 0;  // Chord on the unit sphere.
  float through_share = 0.5f;
  cloud::Points points;
  std::vector<float> range;
  std::shared_ptr<pcl::PointCloud<pcl::PointXYZ>> directions;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
};

FreeSpace::FreeSpace(const cloud::Points& scan, const Eigen::Vector3f& viewpoint,
                     const FreeSpaceOptions& options, const std::vector<bool>& unreliable)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.viewpoint = viewpoint;
  s.margin = static_cast<float>(options.margin);
  s.through_share = static_cast<float>(options.through_share);
  s.directions = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f& p = scan[i];
    const Eigen::Vector3f d = p - viewpoint;
    const float r = d.norm();
    if (!p.allFinite() || !(r > 0) || (!unreliable.empty() && unreliable[i])) continue;
    const Eigen::Vector3f u = d / r;
    s.points.push_back(p);
    s.range.push_back(r);
    s.directions->push_back(pcl::PointXYZ(u.x(), u.y(), u.z()));
  }
  if (s.directions->size() < 3) return;
  s.tree.setInputCloud(s.directions);
  std::vector<size_t> all(s.directions->size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  s.beam_radius = static_cast<float>(options.beams * MedianBeamAngle(s.tree, *s.directions, all));
}

FreeSpace::~FreeSpace() = default;
FreeSpace::FreeSpace(FreeSpace&&) noexcept = default;

Evidence FreeSpace::At(const Eigen::Vector3f& p) const {
  const Impl& s = *impl_;
  if (!(s.beam_radius > 0) || !p.allFinite()) return Evidence::kNone;
  const Eigen::Vector3f d = p - s.viewpoint;
  const float r = d.norm();
  if (!(r > s.margin)) return Evidence::kNone;
  const Eigen::Vector3f u = d / r;
  // Returns within margin of p lie within about margin / r of its direction.
  const float radius = std::max(s.beam_radius, s.margin / r);
  pcl::Indices near;
  std::vector<float> squared;
  s.tree.radiusSearch(pcl::PointXYZ(u.x(), u.y(), u.z()), radius, near, squared);
  int beams = 0, beyond = 0;
  const float beam_squared = s.beam_radius * s.beam_radius;
  for (size_t k = 0; k < near.size(); ++k) {
    const int j = near[k];
    if ((s.points[j] - p).squaredNorm() <= s.margin * s.margin) return Evidence::kSurface;
    if (squared[k] > beam_squared) continue;
    if (std::abs(s.range[j] - r) <= s.margin) return Evidence::kSurface;
    ++beams;
    beyond += s.range[j] > r + s.margin;
  }
  return beams > 0 && static_cast<float>(beyond) > s.through_share * static_cast<float>(beams)
             ? Evidence::kThrough
             : Evidence::kNone;
}

std::vector<bool> PrototypeInFreeSpace(const FreeSpace& space, const cloud::Points& points,
                                       const std::vector<int>& source,
                                       const std::vector<Eigen::Isometry3f>& placements) {
  std::vector<char> free(points.size(), 0);
  ForEachIndex(points.size(), [&](size_t i) {
    int surface = 0, through = 0;
    for (size_t m = 0; m < placements.size(); ++m) {
      if (static_cast<int>(m) == source[i]) continue;
      const Evidence e = space.At(placements[m] * points[i]);
      surface += e == Evidence::kSurface;
      through += e == Evidence::kThrough;
    }
    free[i] = through > surface;
  });
  return std::vector<bool>(free.begin(), free.end());
}

}  // namespace percept::completion
