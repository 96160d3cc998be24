#include "core/completion/hole_filling.h"

#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>

namespace percept::completion {
namespace {

struct Frame {
  Eigen::Vector3f centre;
  Eigen::Matrix3f axes;  // Columns: first and second in-plane axis, then depth.
};

Frame PrincipalFrame(const cloud::Points& points) {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  for (const auto& p : points) centre += p;
  centre /= static_cast<float>(points.size());
  Eigen::Matrix3f covariance = Eigen::Matrix3f::Zero();
  for (const auto& p : points) covariance += (p - centre) * (p - centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> solver(covariance);
  Frame f{centre, Eigen::Matrix3f()};
  f.axes.col(0) = solver.eigenvectors().col(2);
  f.axes.col(1) = solver.eigenvectors().col(1);
  f.axes.col(2) = solver.eigenvectors().col(0);
  return f;
}

// Depth sums per cell of a width x height grid; count 0 = empty.
struct Grid {
  int width = 0, height = 0;
  std::vector<double> depth;
  std::vector<int> count;
  double Mean(int x, int y) const { return depth[y * width + x] / count[y * width + x]; }
  bool Occupied(int x, int y) const { return count[y * width + x] > 0; }
};

// Linear interpolation along a line of cells (x0, y0) + k (dx, dy): for
// each empty cell between two occupied ones, adds the estimate to sum/n.
void InterpolateLine(const Grid& g, int x0, int y0, int dx, int dy, int length,
                     std::vector<double>* sum, std::vector<int>* n) {
  int last = -1;
  for (int k = 0; k < length; ++k) {
    const int x = x0 + k * dx, y = y0 + k * dy;
    if (!g.Occupied(x, y)) continue;
    if (last >= 0 && k - last > 1) {
      const double a = g.Mean(x0 + last * dx, y0 + last * dy), b = g.Mean(x, y);
      for (int j = last + 1; j < k; ++j) {
        const double t = static_cast<double>(j - last) / (k - last);
        const int cell = (y0 + j * dy) * g.width + (x0 + j * dx);
        (*sum)[cell] += (1 - t) * a + t * b;
        ++(*n)[cell];
      }
    }
    last = k;
  }
}

}  // namespace

cloud::Points FillHolesLinearly(const cloud::Points& points, double cell) {
  if (points.size() < 3 || !(cell > 0)) return points;
  const Frame f = PrincipalFrame(points);
  std::vector<Eigen::Vector3f> local;
  Eigen::Vector2f lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
  for (const auto& p : points) {
    local.push_back(f.axes.transpose() * (p - f.centre));
    lo = lo.cwiseMin(local.back().head<2>());
    hi = hi.cwiseMax(local.back().head<2>());
  }
  Grid g;
  g.width = static_cast<int>(std::floor((hi.x() - lo.x()) / cell)) + 1;
  g.height = static_cast<int>(std::floor((hi.y() - lo.y()) / cell)) + 1;
  g.depth.assign(static_cast<size_t>(g.width) * g.height, 0);
  g.count.assign(g.depth.size(), 0);
  for (const auto& q : local) {
    const int x = static_cast<int>((q.x() - lo.x()) / cell);
    const int y = static_cast<int>((q.y() - lo.y()) / cell);
    g.depth[y * g.width + x] += q.z();
    ++g.count[y * g.width + x];
  }
  std::vector<double> sum(g.depth.size(), 0);
  std::vector<int> n(g.depth.size(), 0);
  for (int y = 0; y < g.height; ++y) InterpolateLine(g, 0, y, 1, 0, g.width, &sum, &n);
  for (int x = 0; x < g.width; ++x) InterpolateLine(g, x, 0, 0, 1, g.height, &sum, &n);
  cloud::Points out = points;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const int c = y * g.width + x;
      if (g.count[c] > 0 || n[c] == 0) continue;
      const Eigen::Vector3f q(lo.x() + (x + 0.5f) * cell, lo.y() + (y + 0.5f) * cell,
                              static_cast<float>(sum[c] / n[c]));
      out.push_back(f.centre + f.axes * q);
    }
  }
  return out;
}

}  // namespace percept::completion
