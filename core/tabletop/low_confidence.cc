#include "core/tabletop/low_confidence.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <utility>

#include <opencv2/imgproc.hpp>

namespace percept::tabletop {
namespace {

// The table's convex hull in plane coordinates, and a point-in-hull test
// for rays from the viewpoint.
class HullTest {
 public:
  explicit HullTest(const Segmentation& seg)
      : n_(seg.normal), d_(seg.d), u_(seg.normal.unitOrthogonal()), v_(seg.normal.cross(u_)) {
    for (const Eigen::Vector3f& p : seg.hull) polygon_.emplace_back(u_.dot(p), v_.dot(p));
    double area = 0;
    for (size_t i = 0; i < polygon_.size(); ++i) {
      const Eigen::Vector2f& a = polygon_[i];
      const Eigen::Vector2f& b = polygon_[(i + 1) % polygon_.size()];
      area += static_cast<double>(a.x()) * b.y() - static_cast<double>(b.x()) * a.y();
    }
    orientation_ = area >= 0 ? 1.f : -1.f;
  }

  // Whether the ray from `origin` through `p` crosses the table plane inside
  // the hull.
  bool RayInside(const Eigen::Vector3f& origin, const Eigen::Vector3f& p) const {
    if (polygon_.size() < 3) return false;
    const Eigen::Vector3f dir = p - origin;
    const float along = n_.dot(dir);
    if (!(along < 0)) return false;  // The ray must go down to the plane.
    const float t = -(n_.dot(origin) + d_) / along;
    if (!(t > 0)) return false;
    const Eigen::Vector3f q = origin + t * dir;
    const Eigen::Vector2f x(u_.dot(q), v_.dot(q));
    for (size_t i = 0; i < polygon_.size(); ++i) {
      const Eigen::Vector2f e = polygon_[(i + 1) % polygon_.size()] - polygon_[i];
      const Eigen::Vector2f r = x - polygon_[i];
      if (orientation_ * (e.x() * r.y() - e.y() * r.x()) < 0) return false;
    }
    return true;
  }

 private:
  Eigen::Vector3f n_;
  float d_;
  Eigen::Vector3f u_, v_;
  std::vector<Eigen::Vector2f> polygon_;
  float orientation_ = 1;
};

float MedianTableConfidence(const LowConfidenceInput& in) {
  std::vector<float> values;
  const auto& c = *in.confidence;
  for (size_t i = 0; i < c.size(); ++i) {
    if (in.seg->roles[i] == PointRole::kTable && std::isfinite(c[i])) values.push_back(c[i]);
  }
  if (values.empty()) return 0;
  auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// Pixels within Chebyshev distance 2 (a gap of one pixel bridged).
template <typename F>
void ForLinked(uint32_t width, uint32_t height, uint32_t i, F&& f) {
  const int x = static_cast<int>(i % width), y = static_cast<int>(i / width);
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      const int nx = x + dx, ny = y + dy;
      if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= static_cast<int>(width) ||
          ny >= static_cast<int>(height))
        continue;
      f(static_cast<uint32_t>(ny) * width + static_cast<uint32_t>(nx));
    }
  }
}

// The convex outline of a pixel set as a filled mask.
cv::Mat ConvexMask(uint32_t width, uint32_t height, const std::vector<uint32_t>& pixels) {
  std::vector<cv::Point> xy;
  xy.reserve(pixels.size());
  for (uint32_t i : pixels)
    xy.emplace_back(static_cast<int>(i % width), static_cast<int>(i / width));
  cv::Mat mask(static_cast<int>(height), static_cast<int>(width), CV_8UC1, cv::Scalar(0));
  std::vector<cv::Point> hull;
  cv::convexHull(xy, hull);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  return mask;
}

}  // namespace

std::vector<std::vector<uint32_t>> LowConfidenceRegions(const LowConfidenceInput& in,
                                                        const SegmentationOptions& o) {
  std::vector<std::vector<uint32_t>> regions;
  if (!(o.low_confidence_share > 0)) return regions;
  const float limit = static_cast<float>(o.low_confidence_share) * MedianTableConfidence(in);
  if (!(limit > 0)) return regions;
  const HullTest hull(*in.seg);
  const size_t n = in.points->size();
  std::vector<char> low(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (!(*in.usable)[i] || !((*in.confidence)[i] < limit)) continue;
    const Eigen::Vector3f& p = (*in.points)[i];
    const float h = in.seg->Height(p);
    if (h < -o.low_confidence_depth || h > o.max_height) continue;
    low[i] = hull.RayInside(in.viewpoint, p);
  }
  std::vector<char> visited(n, 0);
  for (uint32_t seed = 0; seed < n; ++seed) {
    if (!low[seed] || visited[seed]) continue;
    std::vector<uint32_t> region;
    std::deque<uint32_t> queue{seed};
    visited[seed] = 1;
    while (!queue.empty()) {
      const uint32_t i = queue.front();
      queue.pop_front();
      region.push_back(i);
      ForLinked(in.width, in.height, i, [&](uint32_t j) {
        if (!low[j] || visited[j]) return;
        visited[j] = 1;
        queue.push_back(j);
      });
    }
    if (static_cast<int>(region.size()) < o.min_cluster_points) continue;
    std::sort(region.begin(), region.end());
    regions.push_back(std::move(region));
  }
  return regions;
}

void AttachLowConfidenceRegions(uint32_t width, uint32_t height,
                                std::vector<std::vector<uint32_t>>* regions,
                                std::vector<std::vector<uint32_t>>* clusters) {
  for (auto& region : *regions) {
    const cv::Mat mask = ConvexMask(width, height, region);
    for (auto& c : *clusters) {
      if (c.empty() || c.size() > region.size()) continue;
      size_t inside = 0;
      for (uint32_t i : c) {
        inside += mask.at<uint8_t>(static_cast<int>(i / width), static_cast<int>(i % width)) != 0;
      }
      if (2 * inside < c.size()) continue;
      region.insert(region.end(), c.begin(), c.end());
      c.clear();
    }
  }
  clusters->erase(
      std::remove_if(clusters->begin(), clusters->end(), [](const auto& c) { return c.empty(); }),
      clusters->end());
}

namespace {

// The cut of the ray from `viewpoint` through `p` with the upright plane
// `w . x = distance` (w horizontal, unit); nullopt when the ray does not face it.
std::optional<Eigen::Vector3f> CutUpright(const Eigen::Vector3f& viewpoint,
                                          const Eigen::Vector3f& p, const Eigen::Vector3f& w,
                                          float distance) {
  const Eigen::Vector3f dir = p - viewpoint;
  const float facing = w.dot(dir);
  if (!(facing > 0)) return std::nullopt;
  return viewpoint + (distance / facing) * dir;
}

float Percentile(std::vector<float> values, int percent) {
  const size_t k = std::min(values.size() - 1, values.size() * static_cast<size_t>(percent) / 100);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

float RayHeight(const cloud::Points& points, const std::vector<uint32_t>& region,
                const Segmentation& seg, const Eigen::Vector3f& viewpoint) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const Eigen::Vector3f& n = seg.normal;
  const auto horizontal = [&](const Eigen::Vector3f& v) -> Eigen::Vector3f {
    return v - n.dot(v) * n;
  };
  std::vector<std::pair<float, uint32_t>> crossings;  // Horizontal distance, index.
  std::vector<Eigen::Vector3f> at;                    // Table crossing per entry.
  for (uint32_t i : region) {
    const Eigen::Vector3f dir = points[i] - viewpoint;
    const float along = n.dot(dir);
    if (!(along < 0)) continue;
    const float t = -(n.dot(viewpoint) + seg.d) / along;
    if (!(t > 0)) continue;
    const Eigen::Vector3f q = viewpoint + t * dir;
    crossings.emplace_back(horizontal(q - viewpoint).norm(), i);
    at.push_back(q);
  }
  if (crossings.size() < 3) return kNaN;
  std::vector<size_t> order(crossings.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  const size_t foot_rank = crossings.size() / 10;
  std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(foot_rank),
                   order.end(),
                   [&](size_t a, size_t b) { return crossings[a].first < crossings[b].first; });
  const Eigen::Vector3f foot = at[order[foot_rank]];
  Eigen::Vector3f w = horizontal(foot - viewpoint);
  if (!(w.norm() > 1e-6f)) return kNaN;
  w.normalize();
  const Eigen::Vector3f across = n.cross(w);
  const float front = w.dot(foot - viewpoint);
  std::vector<float> lateral;
  for (const auto& c : crossings) {
    if (auto x = CutUpright(viewpoint, points[c.second], w, front)) {
      lateral.push_back(across.dot(*x - foot));
    }
  }
  if (lateral.size() < 3) return kNaN;
  const float width = Percentile(lateral, 95) - Percentile(lateral, 5);
  std::vector<float> heights;
  for (const auto& c : crossings) {
    if (auto x = CutUpright(viewpoint, points[c.second], w, front + width / 2)) {
      heights.push_back(std::max(0.f, seg.Height(*x)));
    }
  }
  if (heights.size() < 3) return kNaN;
  return Percentile(std::move(heights), 98);
}

}  // namespace percept::tabletop
