#include "core/completion/shape.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>

namespace percept::completion {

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
  Eigen::Vector3f low = Eigen::Vector3f::Constant(INFINITY), high = -low;
  for (const auto& p : points) {
    const Eigen::Vector3f q = axes.transpose() * p;
    low = low.cwiseMin(q);
    high = high.cwiseMax(q);
  }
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

std::array<double, 3> EntityFeatures(const cloud::Points& points, const OrientedBox& box) {
  const Eigen::Vector3d edges = box.size.cast<double>().cwiseMax(0.01);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points) centroid += p.cast<double>();
  centroid /= static_cast<double>(points.size());
  double radius = 0.01;
  for (const auto& p : points) radius = std::max(radius, (p.cast<double>() - centroid).norm());
  return {std::log(edges.prod()) / 3, edges[1] / edges[0], std::log(radius)};
}

}  // namespace percept::completion
