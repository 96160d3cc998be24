#include "core/completion/entities.h"

#include <algorithm>
#include <cmath>

#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include "absl/strings/str_cat.h"

namespace percept::completion {
namespace {

constexpr double kAutoSpacings = 3;

// Median distance of a point to its nearest neighbour (over up to 2000
// evenly spread points).
double MedianSpacing(const pcl::search::KdTree<pcl::PointXYZ>& tree) {
  const auto& cloud = *tree.getInputCloud();
  const size_t stride = std::max<size_t>(1, cloud.size() / 2000);
  std::vector<float> spacing;
  pcl::Indices index(2);
  std::vector<float> squared(2);
  for (size_t i = 0; i < cloud.size(); i += stride) {
    if (tree.nearestKSearch(cloud[i], 2, index, squared) == 2) spacing.push_back(squared[1]);
  }
  if (spacing.empty()) return 0.1;
  std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
  return std::max(1e-3, std::sqrt(static_cast<double>(spacing[spacing.size() / 2])));
}

}  // namespace

absl::StatusOr<std::vector<EntityRegion>> FindEntities(const cloud::Points& points,
                                                       const std::vector<int32_t>& labels,
                                                       const std::vector<int32_t>& classes,
                                                       double tolerance, int min_points,
                                                       const CancelToken& cancel) {
  if (labels.size() != points.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("labels: ", labels.size(), " labels for ", points.size(), " points"));
  }
  if (!(tolerance >= 0) || min_points < 1) {
    return absl::InvalidArgumentError("entity tolerance must be >= 0 and min_points >= 1");
  }
  std::vector<EntityRegion> regions;
  for (int32_t label : classes) {
    if (cancel.Cancelled()) return absl::CancelledError("cancelled while finding entities");
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    std::vector<uint32_t> original;
    for (size_t i = 0; i < points.size(); ++i) {
      if (labels[i] != label || !points[i].allFinite()) continue;
      cloud->push_back(pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z()));
      original.push_back(static_cast<uint32_t>(i));
    }
    if (cloud->size() < static_cast<size_t>(min_points)) continue;
    auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    tree->setInputCloud(cloud);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extract;
    extract.setClusterTolerance(tolerance > 0 ? tolerance : kAutoSpacings * MedianSpacing(*tree));
    extract.setMinClusterSize(min_points);
    extract.setMaxClusterSize(static_cast<int>(cloud->size()));
    extract.setSearchMethod(tree);
    extract.setInputCloud(cloud);
    std::vector<pcl::PointIndices> clusters;
    extract.extract(clusters);
    std::vector<EntityRegion> found;
    for (const auto& cluster : clusters) {
      EntityRegion region{label, {}};
      for (int i : cluster.indices) region.indices.push_back(original[i]);
      std::sort(region.indices.begin(), region.indices.end());
      found.push_back(std::move(region));
    }
    std::sort(found.begin(), found.end(),
              [](const auto& a, const auto& b) { return a.indices[0] < b.indices[0]; });
    regions.insert(regions.end(), found.begin(), found.end());
  }
  return regions;
}

}  // namespace percept::completion
