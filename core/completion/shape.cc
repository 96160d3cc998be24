#include "core/completion/shape.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <optional>

#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <Eigen/Eigenvalues>

namespace percept::completion {
namespace {

// Lowest and highest coordinate of the points along each column of `axes`.
void Extents(const cloud::Points& points, const Eigen::Matrix3f& axes, Eigen::Vector3f* low,
             Eigen::Vector3f* high) {
  *low = Eigen::Vector3f::Constant(INFINITY);
  *high = -*low;
  for (const auto& p : points) {
    const Eigen::Vector3f q = axes.transpose() * p;
    *low = low->cwiseMin(q);
    *high = high->cwiseMax(q);
  }
}

}  // namespace

OrientedBox FitBox(const cloud::Points& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p.cast<double>();
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    covariance += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  Eigen::Matrix3f axes = solver.eigenvectors().cast<float>();
  Eigen::Vector3f low, high;
  Extents(points, axes, &low, &high);
  Eigen::Vector3f size = high - low;
  std::array<int, 3> order = {0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int a, int b) { return size[a] > size[b]; });
  OrientedBox box;
  Eigen::Matrix3f sorted;
  for (int i = 0; i < 3; ++i) {
    sorted.col(i) = axes.col(order[i]);
    box.size[i] = size[order[i]];
  }
  if (sorted.determinant() < 0) sorted.col(2) = -sorted.col(2);
  const Eigen::Vector3f centre = axes * ((low + high) / 2);
  box.frame.linear() = sorted;
  box.frame.translation() = centre;
  return box;
}

namespace {

// The unit normal of the plane that most of `cloud` lies on and its
// inliers, or nullopt.
std::optional<Eigen::Vector3f> LargestPlane(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud,
                                            double distance, pcl::PointIndices* inliers) {
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(distance);
  sac.setMaxIterations(200);
  sac.setOptimizeCoefficients(true);
  sac.setInputCloud(cloud);
  pcl::ModelCoefficients plane;
  sac.segment(*inliers, plane);
  if (plane.values.size() < 3) return std::nullopt;
  const Eigen::Vector3f normal(plane.values[0], plane.values[1], plane.values[2]);
  if (!(normal.norm() > 0.5f)) return std::nullopt;
  return normal.normalized();
}

}  // namespace

std::vector<Eigen::Vector3f> PlaneNormals(const cloud::Points& points, double plane_distance,
                                          int count, double min_share) {
  std::vector<Eigen::Vector3f> normals;
  if (points.size() < 10) return normals;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  while (static_cast<int>(normals.size()) < count && cloud->size() >= 10) {
    pcl::PointIndices inliers;
    const auto normal = LargestPlane(cloud, plane_distance, &inliers);
    if (!normal || inliers.indices.size() < min_share * points.size()) break;
    normals.push_back(*normal);
    std::vector<bool> used(cloud->size(), false);
    for (int i : inliers.indices) used[i] = true;
    auto rest = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    for (size_t i = 0; i < cloud->size(); ++i) {
      if (!used[i]) rest->push_back((*cloud)[i]);
    }
    cloud = rest;
  }
  return normals;
}

OrientedBox FitPlaneBox(const cloud::Points& points, double plane_distance) {
  const std::vector<Eigen::Vector3f> normals = PlaneNormals(points, plane_distance, 1, 1.0 / 3);
  if (normals.empty()) return FitBox(points);
  return FitBoxOnPlane(points, normals.front());
}

OrientedBox FitBoxOnPlane(const cloud::Points& points, const Eigen::Vector3f& plane_normal) {
  if (points.empty() || !(plane_normal.norm() > 0.5f)) return FitBox(points);
  const Eigen::Vector3f normal = plane_normal.normalized();
  // Any two in-plane axes, then the rotation in the plane whose bounding
  // rectangle has the least area (a search in 1-degree steps, refined to
  // 0.1 degree): principal axes tilt when one side holds more points.
  const Eigen::Vector3f u = normal.unitOrthogonal(), v = normal.cross(u);
  std::vector<Eigen::Vector2f> flat;
  flat.reserve(points.size());
  for (const auto& p : points) flat.emplace_back(u.dot(p), v.dot(p));
  const auto area = [&](float angle) {
    const Eigen::Vector2f a(std::cos(angle), std::sin(angle)), b(-a.y(), a.x());
    float lo_a = INFINITY, hi_a = -INFINITY, lo_b = INFINITY, hi_b = -INFINITY;
    for (const auto& q : flat) {
      lo_a = std::min(lo_a, a.dot(q)), hi_a = std::max(hi_a, a.dot(q));
      lo_b = std::min(lo_b, b.dot(q)), hi_b = std::max(hi_b, b.dot(q));
    }
    return (hi_a - lo_a) * (hi_b - lo_b);
  };
  constexpr float kDegree = std::numbers::pi_v<float> / 180;
  float best = 0;
  for (int d = 1; d < 90; ++d) {
    if (area(d * kDegree) < area(best)) best = d * kDegree;
  }
  const float coarse = best;
  for (int d = -10; d <= 10; ++d) {
    const float angle = coarse + 0.1f * d * kDegree;
    if (area(angle) < area(best)) best = angle;
  }
  const Eigen::Vector3f a = std::cos(best) * u + std::sin(best) * v;
  Eigen::Matrix3f axes;
  axes << a, normal.cross(a), normal;
  Eigen::Vector3f low, high;
  Extents(points, axes, &low, &high);
  Eigen::Vector3f size = high - low;
  if (size[1] > size[0]) {  // The longer in-plane edge first.
    axes.col(0).swap(axes.col(1));
    axes.col(2) = -axes.col(2);
    std::swap(size[0], size[1]);
    std::swap(low[0], low[1]);
    std::swap(high[0], high[1]);
    low[2] = -low[2], high[2] = -high[2];
    std::swap(low[2], high[2]);
  }
  OrientedBox box;
  box.frame.linear() = axes;
  box.frame.translation() = axes * ((low + high) / 2);
  box.size = size;
  return box;
}

std::array<double, 3> EntityFeatures(const cloud::Points& points, const OrientedBox& box) {
  const double a = std::max(0.01, static_cast<double>(box.size[0]));
  const double b = std::max(0.01, static_cast<double>(box.size[1]));
  const Eigen::Matrix<float, 2, 3> to_plane = box.frame.linear().leftCols<2>().transpose();
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : points) centroid += (to_plane * p).cast<double>();
  centroid /= static_cast<double>(points.size());
  double radius = 0.01;
  for (const auto& p : points) {
    radius = std::max(radius, ((to_plane * p).cast<double>() - centroid).norm());
  }
  return {std::log(a * b) / 2, std::min(a, b) / std::max(a, b), std::log(radius)};
}

}  // namespace percept::completion
