#include "core/kitchen/features.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace percept::kitchen {
namespace {

std::pair<float, float> Quantiles(std::vector<float> v, double q) {
  if (v.empty()) return {0, 0};
  const size_t lo = static_cast<size_t>(q * (v.size() - 1));
  const size_t hi = static_cast<size_t>((1 - q) * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + lo, v.end());
  const float a = v[lo];
  std::nth_element(v.begin(), v.begin() + hi, v.end());
  return {a, v[hi]};
}

}  // namespace

Eigen::Vector3f RegionGeometry::At(float a, float b) const {
  const Eigen::Vector3f base = centroid - u * u.dot(centroid) - v * v.dot(centroid);
  return base + a * u + b * v;
}

RegionGeometry Describe(const cloud::Points& points, const Region& region, double q) {
  RegionGeometry g;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (uint32_t i : region.points) {
    sum += points[i].cast<double>();
    g.box.extend(points[i]);
  }
  const size_t n = std::max<size_t>(region.points.size(), 1);
  g.centroid = (sum / static_cast<double>(n)).cast<float>();
  if (region.orientation == Orientation::kVertical) {
    PlaneAxes(region.normal, &g.u, &g.v);
  } else {
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (uint32_t i : region.points) {
      const Eigen::Vector2d d = (points[i] - g.centroid).head<2>().cast<double>();
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Eigen::Vector2d major = eig.eigenvectors().col(1);
    g.u = Eigen::Vector3f(static_cast<float>(major.x()), static_cast<float>(major.y()), 0);
    g.u = (g.u - region.normal * region.normal.dot(g.u)).normalized();
    g.v = region.normal.cross(g.u).normalized();
  }
  std::vector<float> a, b, z;
  a.reserve(n);
  b.reserve(n);
  z.reserve(n);
  for (uint32_t i : region.points) {
    a.push_back(g.u.dot(points[i]));
    b.push_back(g.v.dot(points[i]));
    z.push_back(points[i].z());
  }
  std::tie(g.u_min, g.u_max) = Quantiles(a, q);
  std::tie(g.v_min, g.v_max) = Quantiles(b, q);
  std::tie(g.z_min, g.z_max) = Quantiles(z, q / 2);
  return g;
}

std::vector<double> HorizontalFeatures(const RegionGeometry& g) {
  return {g.centroid.z(), g.Width(), g.Height()};
}

std::vector<double> VerticalFeatures(const RegionGeometry& g, double floor_z, double ceiling_z) {
  return {g.z_max - g.z_min, g.z_min - floor_z, ceiling_z - g.z_max, g.Width()};
}

std::vector<double> FurnitureFeatures(const RegionGeometry& g, const FixtureSummary& f,
                                      double facing) {
  return {g.Height(),
          g.Width(),
          static_cast<double>(f.handles),
          static_cast<double>(f.knobs),
          f.min_distance,
          static_cast<double>(f.horizontal_handles),
          f.longest_handle,
          facing};
}

std::vector<std::pair<int, int>> NeighbourPairs(const std::vector<const RegionGeometry*>& items,
                                                double gap) {
  std::vector<std::pair<int, int>> out;
  for (size_t i = 0; i < items.size(); ++i) {
    for (size_t j = i + 1; j < items.size(); ++j) {
      const Eigen::AlignedBox3f& a = items[i]->box;
      const Eigen::AlignedBox3f& b = items[j]->box;
      const Eigen::Vector3f lo = a.min().cwiseMax(b.min()), hi = a.max().cwiseMin(b.max());
      const Eigen::Vector3f sep = (lo - hi).cwiseMax(0.f);
      if (sep.norm() <= gap) out.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
  }
  return out;
}

}  // namespace percept::kitchen
