#include "core/tabletop/amplitude.h"

#include <cmath>
#include <deque>

#include <Eigen/Eigenvalues>

namespace percept::tabletop {
namespace {

bool IsGrowable(PointRole r) {
  return r == PointRole::kTable || r == PointRole::kNear || r == PointRole::kOutside;
}

// The 4-neighbours of pixel i in the image.
template <typename F>
void ForNeighbours(const AmplitudeInput& in, uint32_t i, F&& f) {
  const uint32_t x = i % in.width, y = i / in.width;
  if (x > 0) f(i - 1);
  if (x + 1 < in.width) f(i + 1);
  if (y > 0) f(i - in.width);
  if (y + 1 < in.height) f(i + in.width);
}

AmplitudeStats TableStats(const AmplitudeInput& in) {
  const auto& roles = in.seg->roles;
  const auto& a = *in.amplitude;
  AmplitudeStats s;
  double sum = 0, sum2 = 0, diff_sum = 0;
  size_t n = 0, with_neighbours = 0;
  for (uint32_t i = 0; i < roles.size(); ++i) {
    if (roles[i] != PointRole::kTable || !std::isfinite(a[i])) continue;
    sum += a[i];
    sum2 += static_cast<double>(a[i]) * a[i];
    ++n;
    double local = 0;
    int count = 0;
    ForNeighbours(in, i, [&](uint32_t j) {
      if (roles[j] == PointRole::kTable && std::isfinite(a[j])) {
        local += std::abs(a[i] - a[j]);
        ++count;
      }
    });
    if (count > 0) {
      diff_sum += local / count;
      ++with_neighbours;
    }
  }
  if (n < 2 || with_neighbours == 0) return s;
  s.used = true;
  s.mean = sum / static_cast<double>(n);
  s.sigma = std::sqrt(std::max(0.0, sum2 / static_cast<double>(n) - s.mean * s.mean));
  s.mean_difference = diff_sum / static_cast<double>(with_neighbours);
  return s;
}

struct Region {
  std::vector<uint32_t> pixels;
  size_t table = 0;
  double amplitude = 0, height = 0;
  size_t in_plane = 0;  // Points within plane_distance of the table plane.
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
};

Region Grow(const AmplitudeInput& in, const AmplitudeStats& s, double gap, uint32_t seed,
            std::vector<char>& visited) {
  const auto& a = *in.amplitude;
  const auto& p = *in.points;
  Region r;
  std::deque<uint32_t> queue{seed};
  visited[seed] = 1;
  while (!queue.empty()) {
    const uint32_t i = queue.front();
    queue.pop_front();
    r.pixels.push_back(i);
    ForNeighbours(in, i, [&](uint32_t j) {
      if (visited[j] || !IsGrowable(in.seg->roles[j]) || !std::isfinite(a[j])) return;
      if (std::abs(a[i] - a[j]) > s.mean_difference / 2) return;
      if (std::abs(a[j] - a[seed]) > 2 * s.sigma) return;
      if ((p[i] - p[j]).norm() > gap) return;
      visited[j] = 1;
      queue.push_back(j);
    });
  }
  return r;
}

void Describe(const AmplitudeInput& in, double plane_distance, Region* r) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (uint32_t i : r->pixels) {
    if (in.seg->roles[i] == PointRole::kTable) ++r->table;
    r->amplitude += (*in.amplitude)[i];
    const double h = in.seg->Height((*in.points)[i]);
    r->height += h;
    r->in_plane += std::abs(h) <= plane_distance;
    mean += (*in.points)[i].cast<double>();
  }
  const double n = static_cast<double>(r->pixels.size());
  r->amplitude /= n;
  r->height /= n;
  if (r->pixels.size() < 10) return;
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (uint32_t i : r->pixels) {
    const Eigen::Vector3d d = (*in.points)[i].cast<double>() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  r->normal = eig.eigenvectors().col(0).cast<float>();
}

void Relabel(const AmplitudeInput& in, const AmplitudeStats& s, const SegmentationOptions& o,
             const Region& r) {
  auto& roles = in.seg->roles;
  const bool distinctive = std::abs(r.amplitude - s.mean) > 2 * s.sigma;
  const bool mostly_table = 2 * r.table >= r.pixels.size();
  // Flat: its normal agrees with the table's, or (small or strip-like
  // regions, whose own normal is ill-defined) 90 % of it lies in the plane.
  const bool flat =
      r.normal.squaredNorm() == 0 ||
      std::abs(r.normal.dot(in.seg->normal)) >= std::cos(o.merge_normal_deg * M_PI / 180.0) ||
      10 * r.in_plane >= 9 * r.pixels.size();
  if (mostly_table && !distinctive && flat) {
    for (uint32_t i : r.pixels) {
      if (in.seg->Height((*in.points)[i]) < o.near_height) roles[i] = PointRole::kTable;
    }
    return;
  }
  const bool small = static_cast<int>(r.pixels.size()) <= o.shadow_max_points;
  if (small && distinctive && std::abs(r.height) < o.near_height) {
    for (uint32_t i : r.pixels) roles[i] = PointRole::kShadow;
    return;
  }
  for (uint32_t i : r.pixels) {
    if (roles[i] == PointRole::kTable) roles[i] = PointRole::kNear;
  }
}

}  // namespace

AmplitudeStats GrowAmplitudeRegions(const AmplitudeInput& in, const SegmentationOptions& o) {
  const AmplitudeStats s = TableStats(in);
  if (!s.used) return s;
  std::vector<char> visited(in.seg->roles.size(), 0);
  std::vector<Region> regions;
  for (uint32_t i = 0; i < in.seg->roles.size(); ++i) {
    if (visited[i] || !IsGrowable(in.seg->roles[i]) || !std::isfinite((*in.amplitude)[i])) continue;
    regions.push_back(Grow(in, s, o.cluster_tolerance, i, visited));
    Describe(in, o.plane_distance, &regions.back());
  }
  for (const Region& r : regions) Relabel(in, s, o, r);
  if (in.region != nullptr) {
    in.region->assign(in.seg->roles.size(), -1);
    for (size_t k = 0; k < regions.size(); ++k) {
      for (uint32_t i : regions[k].pixels) (*in.region)[i] = static_cast<int32_t>(k);
    }
  }
  return s;
}

}  // namespace percept::tabletop
