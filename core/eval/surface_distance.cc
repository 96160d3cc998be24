#include "core/eval/surface_distance.h"

#include <cmath>
#include <limits>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

namespace percept::eval {
namespace {

double MeanDistance(const cloud::Points& from, const NearestPoints& to) {
  double sum = 0;
  for (const auto& p : from) sum += to.Distance(p);
  return sum / static_cast<double>(from.size());
}

}  // namespace

struct NearestPoints::Impl {
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  bool empty = true;
};

NearestPoints::NearestPoints(const cloud::Points& points) : impl_(std::make_unique<Impl>()) {
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : points) {
    if (p.allFinite()) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  impl_->empty = cloud->empty();
  if (!impl_->empty) impl_->tree.setInputCloud(cloud);
}

NearestPoints::~NearestPoints() = default;

double NearestPoints::Distance(const Eigen::Vector3f& p) const {
  if (impl_->empty || !p.allFinite()) return std::numeric_limits<double>::infinity();
  pcl::Indices index(1);
  std::vector<float> squared(1);
  impl_->tree.nearestKSearch(pcl::PointXYZ(p.x(), p.y(), p.z()), 1, index, squared);
  return std::sqrt(squared[0]);
}

double ShareWithin(const cloud::Points& from, const cloud::Points& to, double limit) {
  if (from.empty()) return 0;
  const NearestPoints nearest(to);
  size_t near = 0;
  for (const auto& p : from) near += nearest.Distance(p) <= limit;
  return static_cast<double>(near) / static_cast<double>(from.size());
}

double ChamferDistance(const cloud::Points& a, const cloud::Points& b) {
  if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
  return (MeanDistance(a, NearestPoints(b)) + MeanDistance(b, NearestPoints(a))) / 2;
}

}  // namespace percept::eval
