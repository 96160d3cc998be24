// Data reduction of labeled training clouds (amn paper, section 2.2) and
// voxel reduction of clouds to label.
//
// Adaptive kd-tree reduction: the points go into a kd-tree (each node
// splits its points at the median of the axis of largest extent, down to
// single points), and whole subtrees are merged into one new point, their
// mean:
//  - kPureSubtrees, the paper's parameter-free variant: every subtree whose
//    points all carry the same label is merged, so large homogeneous areas
//    become a few points and class boundaries keep full resolution (the
//    paper: 36,191 -> 3,944 points). Optionally only subtrees of at most
//    max_group points merge (0: no limit, the paper's variant): then large
//    areas keep one point per max_group, and the reduced set's class mix
//    stays closer to the data's;
//  - kFixedDepth: every subtree at depth d_max is merged, whatever its
//    labels (the merged point takes the majority label; shallower leaves
//    stay as they are).
// O(n log n).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::amn {

enum class ReductionMode { kNone, kPureSubtrees, kFixedDepth };

// A grouping of n input points into m <= n merged points.
struct Reduction {
  std::vector<uint32_t> group_of;  // n: the merged point of each input point.
  std::vector<uint32_t> count;     // m: input points merged into each.
  cloud::Points points;            // m: mean positions.
  std::vector<int32_t> labels;     // m: the (majority) label; empty for voxels.
  size_t impure_points = 0;        // Input points whose label differs from their group's.

  size_t size() const { return count.size(); }
  // m / n; 1 for no input.
  double ratio() const;
};

// Reduces labeled points (labels.size() == points.size(); any int labels).
// d_max in [1, 64] is used by kFixedDepth only, max_group >= 0 by
// kPureSubtrees only. INVALID_ARGUMENT on a size mismatch or a bad d_max.
absl::StatusOr<Reduction> ReduceKdTree(const cloud::Points& points,
                                       const std::vector<int32_t>& labels, ReductionMode mode,
                                       int d_max = 12, size_t max_group = 0);

// Groups points by the cubic voxel of side `leaf` (metres, > 0) that holds
// them; mean positions, no labels.
absl::StatusOr<Reduction> ReduceVoxels(const cloud::Points& points, double leaf);

// Row g of the result = mean of rows {i : group_of[i] == g} of `values`.
Eigen::MatrixXf GroupMeans(const Eigen::MatrixXf& values, const Reduction& reduction);

}  // namespace percept::amn
