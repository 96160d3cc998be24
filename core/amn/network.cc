#include "core/amn/network.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "absl/strings/str_cat.h"

namespace percept::amn {

absl::Status GraphOptions::Validate() const {
  if (neighbours < 1 || neighbours > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("neighbours: ", neighbours, " is outside [1, 64]"));
  }
  if (!(radius >= 0 && std::isfinite(radius))) {
    return absl::InvalidArgumentError(absl::StrCat("radius: ", radius, " must be >= 0"));
  }
  return absl::OkStatus();
}

absl::StatusOr<Neighbourhood> BuildGraph(const cloud::Points& points, const GraphOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  const size_t n = points.size();
  Neighbourhood result;
  result.spacing.assign(n, 0.0f);
  if (n < 2) return result;
  const int k = std::min<int>(options.neighbours, static_cast<int>(n) - 1);

  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(n);
  for (size_t i = 0; i < n; ++i)
    (*cloud)[i] = pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z());
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);

  // neighbour[i * k + m]: the m-th nearest other point of i.
  std::vector<uint32_t> neighbour(n * static_cast<size_t>(k));
  std::vector<float> distance(n * static_cast<size_t>(k));
  const size_t threads = std::clamp<size_t>(std::thread::hardware_concurrency(), 1, n / 1024 + 1);
  auto query = [&](size_t t) {
    pcl::Indices found;
    std::vector<float> squared;
    for (size_t i = t; i < n; i += threads) {
      tree.nearestKSearch((*cloud)[i], k + 1, found, squared);
      size_t m = 0;
      float sum = 0;
      for (size_t r = 0; r < found.size() && m < static_cast<size_t>(k); ++r) {
        if (static_cast<size_t>(found[r]) == i) continue;
        neighbour[i * k + m] = static_cast<uint32_t>(found[r]);
        distance[i * k + m] = std::sqrt(squared[r]);
        sum += distance[i * k + m];
        ++m;
      }
      for (; m < static_cast<size_t>(k); ++m) {  // Only with fewer results than asked.
        neighbour[i * k + m] = neighbour[i * k];
        distance[i * k + m] = std::numeric_limits<float>::infinity();
      }
      result.spacing[i] = sum / static_cast<float>(k);
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(query, t);
  query(0);
  for (std::thread& thread : pool) thread.join();

  const float radius = options.radius > 0 ? static_cast<float>(options.radius)
                                          : std::numeric_limits<float>::infinity();
  auto listed = [&](size_t of, uint32_t other) {
    const uint32_t* begin = neighbour.data() + of * k;
    return std::find(begin, begin + k, other) != begin + k;
  };
  result.edges.reserve(n * static_cast<size_t>(k));
  for (size_t i = 0; i < n; ++i) {
    for (int m = 0; m < k; ++m) {
      const uint32_t j = neighbour[i * k + m];
      const float d = distance[i * k + m];
      if (!(d <= radius) || (m > 0 && neighbour[i * k + m - 1] == j)) continue;
      if (i < j) {
        result.edges.emplace_back(static_cast<uint32_t>(i), j);
        result.length.push_back(d);
      } else if (!listed(j, static_cast<uint32_t>(i))) {
        result.edges.emplace_back(j, static_cast<uint32_t>(i));
        result.length.push_back(d);
      }
    }
  }
  return result;
}

}  // namespace percept::amn
