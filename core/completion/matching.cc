#include "core/completion/matching.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
// GCC 12 flags PCL's own SVD step (transformation_estimation_svd.hpp) with a
// false -Warray-bounds when the ICP template is instantiated here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <pcl/registration/icp.h>
#pragma GCC diagnostic pop
#include <pcl/search/kdtree.h>

namespace percept::completion {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Cloud::Ptr Voxelized(const cloud::Points& points, double voxel) {
  auto raw = std::make_shared<Cloud>();
  for (const auto& p : points) raw->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  auto out = std::make_shared<Cloud>();
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(raw);
  const float leaf = static_cast<float>(voxel);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.filter(*out);
  return out->empty() ? raw : out;
}

constexpr double kAutoInlierSpacings = 1.5;
// An entity's box edge under this share of the reference's is occluded.
constexpr float kShorter = 0.9f;

// Median nearest-neighbour distance in `cloud` (over up to 1000 points).
double MedianSpacing(const pcl::KdTreeFLANN<pcl::PointXYZ>& tree, const Cloud& cloud) {
  const size_t stride = std::max<size_t>(1, cloud.size() / 1000);
  std::vector<float> spacing;
  pcl::Indices index(2);
  std::vector<float> squared(2);
  for (size_t i = 0; i < cloud.size(); i += stride) {
    if (tree.nearestKSearch(cloud[i], 2, index, squared) == 2) spacing.push_back(squared[1]);
  }
  if (spacing.empty()) return 0;
  std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
  return std::sqrt(static_cast<double>(spacing[spacing.size() / 2]));
}

// Rotations of a box frame that keep its plane of the two longest axes.
std::array<Eigen::Matrix3f, 8> BoxSymmetries() {
  std::array<Eigen::Matrix3f, 8> out;
  const Eigen::Matrix3f swap = (Eigen::Matrix3f() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();
  const std::array<Eigen::Vector3f, 4> flips = {
      Eigen::Vector3f(1, 1, 1), Eigen::Vector3f(1, -1, -1), Eigen::Vector3f(-1, 1, -1),
      Eigen::Vector3f(-1, -1, 1)};
  for (int i = 0; i < 4; ++i) {
    out[i] = flips[i].asDiagonal();
    out[i + 4] = swap * flips[i].asDiagonal();
  }
  return out;
}

}  // namespace

struct MatchTarget::Impl {
  MatchOptions options;
  OrientedBox box;
  Cloud::Ptr cloud, fine;  // Voxelized at voxel and at voxel / 3.
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr search, fine_search;

  // Inlier share and rms of `source` moved by `t`.
  std::pair<double, double> Score(const Cloud& source, const Eigen::Isometry3f& t) const {
    pcl::Indices index(1);
    std::vector<float> distance(1);
    const double limit = options.inlier_distance * options.inlier_distance;
    size_t inliers = 0;
    double sum = 0;
    for (const auto& p : source) {
      const Eigen::Vector3f q = t * p.getVector3fMap();
      if (tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, distance) < 1) continue;
      if (distance[0] <= limit) {
        ++inliers;
        sum += distance[0];
      }
    }
    const double share = source.empty() ? 0 : static_cast<double>(inliers) / source.size();
    return {share, inliers ? std::sqrt(sum / inliers) : 0};
  }

  // Share of the reference's points within the inlier distance of
  // `source` (searched by `source_tree`) once moved by `t`: how much of the
  // reference the entity explains. A planar part (a window's curtain)
  // keeps its inliers when the entity slides along it; this share does not.
  double Coverage(const pcl::KdTreeFLANN<pcl::PointXYZ>& source_tree,
                  const Eigen::Isometry3f& t) const {
    pcl::Indices index(1);
    std::vector<float> distance(1);
    const double limit = options.inlier_distance * options.inlier_distance;
    const Eigen::Isometry3f back = t.inverse();
    size_t covered = 0;
    for (const auto& p : *cloud) {
      const Eigen::Vector3f q = back * p.getVector3fMap();
      if (source_tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, distance) > 0 &&
          distance[0] <= limit)
        ++covered;
    }
    return cloud->empty() ? 0 : static_cast<double>(covered) / cloud->size();
  }

  std::vector<Eigen::Isometry3f> Starts(const OrientedBox& entity) const {
    std::vector<Eigen::Isometry3f> starts;
    const Eigen::Vector3f half_ref = box.size / 2;
    for (const Eigen::Matrix3f& s : BoxSymmetries()) {
      const Eigen::Vector3f half = (s * entity.size).cwiseAbs() / 2;  // Entity extents, ref axes.
      // A side anchor only along an axis where the entity is shorter (occluded).
      const int r0 = half[0] < kShorter * half_ref[0] ? 1 : 0;
      const int r1 = half[1] < kShorter * half_ref[1] ? 1 : 0;
      for (int a0 = -r0; a0 <= r0; ++a0) {
        for (int a1 = -r1; a1 <= r1; ++a1) {
          const Eigen::Vector3f shift(a0 * (half_ref[0] - half[0]), a1 * (half_ref[1] - half[1]),
                                      0);
          Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
          t.linear() = box.frame.linear() * s * entity.frame.linear().transpose();
          t.translation() = box.frame * shift - t.linear() * entity.frame.translation();
          starts.push_back(t);
        }
      }
    }
    return starts;
  }
};

namespace {

using Icp = pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>;

void Configure(Icp& icp, const Cloud::Ptr& target,
               const pcl::search::KdTree<pcl::PointXYZ>::Ptr& search, double max_distance,
               int iterations, const Cloud::Ptr& source) {
  icp.setInputTarget(target);
  icp.setSearchMethodTarget(search, true);
  icp.setMaxCorrespondenceDistance(max_distance);
  icp.setMaximumIterations(iterations);
  icp.setTransformationEpsilon(1e-9);
  icp.setInputSource(source);
}

// The best coarse match refined by ICP at a third of the voxel, with
// correspondences no farther than the inlier distance; kept when it does
// not lose inliers.
Match Refine(const MatchTarget::Impl& m, const cloud::Points& entity, const Match& coarse) {
  const Cloud::Ptr source = Voxelized(entity, m.options.voxel / 3);
  Icp icp;
  Configure(icp, m.fine, m.fine_search, m.options.inlier_distance, m.options.iterations, source);
  Cloud aligned;
  icp.align(aligned, coarse.entity_to_reference.matrix());
  const Eigen::Isometry3f t(icp.getFinalTransformation());
  const Cloud::Ptr coarse_source = Voxelized(entity, m.options.voxel);
  const auto [share, rms] = m.Score(*coarse_source, t);
  if (share + 1e-9 < coarse.inlier_share) return coarse;
  return {t, share, rms};
}

}  // namespace

MatchTarget::MatchTarget(const cloud::Points& reference, const OrientedBox& box,
                         const MatchOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->box = box;
  impl_->cloud = Voxelized(reference, options.voxel);
  impl_->tree.setInputCloud(impl_->cloud);
  const double spacing = MedianSpacing(impl_->tree, *impl_->cloud);
  if (!(options.inlier_distance > 0)) {
    impl_->options.inlier_distance = std::max(0.02, kAutoInlierSpacings * spacing);
  }
  impl_->options.max_distance = std::max(options.max_distance, 2 * impl_->options.inlier_distance);
  impl_->search = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  impl_->search->setInputCloud(impl_->cloud);
  impl_->fine = Voxelized(reference, options.voxel / 3);
  impl_->fine_search = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  impl_->fine_search->setInputCloud(impl_->fine);
}

MatchTarget::~MatchTarget() = default;
MatchTarget::MatchTarget(MatchTarget&&) noexcept = default;

Match MatchTarget::Align(const cloud::Points& entity, const OrientedBox& box) const {
  const Impl& m = *impl_;
  const Cloud::Ptr source = Voxelized(entity, m.options.voxel);
  pcl::KdTreeFLANN<pcl::PointXYZ> source_tree;
  source_tree.setInputCloud(source);
  // A start's score: its inlier share plus the share of the reference it
  // covers (both in [0, 1]).
  const auto score = [&](const Eigen::Isometry3f& t) {
    const auto [share, rms] = m.Score(*source, t);
    return std::make_tuple(share + m.Coverage(source_tree, t), share, rms);
  };
  std::vector<std::pair<double, Eigen::Isometry3f>> scored;
  for (const auto& start : m.Starts(box)) scored.emplace_back(std::get<0>(score(start)), start);
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  scored.resize(std::min<size_t>(scored.size(), std::max(1, m.options.refined_starts)));

  Match best;
  double best_score = -1;
  Icp icp;
  Configure(icp, m.cloud, m.search, m.options.max_distance, m.options.iterations, source);
  Cloud aligned;
  for (const auto& [start_score, start] : scored) {
    icp.align(aligned, start.matrix());
    Eigen::Isometry3f t(icp.getFinalTransformation());
    auto [refined_score, share, rms] = score(t);
    if (refined_score < start_score) {
      t = start;
      std::tie(refined_score, share, rms) = score(t);
    }
    if (refined_score > best_score + 1e-9 ||
        (std::abs(refined_score - best_score) <= 1e-9 && rms < best.rms)) {
      best_score = refined_score;
      best = {t, share, rms};
    }
  }
  return Refine(m, entity, best);
}

}  // namespace percept::completion
