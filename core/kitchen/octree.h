// A linear octree over a point set (kitchen CRF paper, section IV-A): the
// points sorted by Morton code, so that the points of any cell at any level
// are one contiguous range found by binary search. It gives the multi-LoD
// scheme its levels of detail (the centroid and normal of every occupied
// cell at a level) and the localized sampling of equations (1)-(3): the
// first sample anywhere, a level l drawn uniformly, the other two samples
// inside the level-l cell that holds the first.
//
// Level 0 is the root cube (the bounding box's largest edge), level l has
// cells of root_size / 2^l metres; depth <= 21.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/cloud/point_cloud.h"

namespace percept::kitchen {

// Morton codes at `depth` of items sorted by code; ranges of cells.
class MortonIndex {
 public:
  MortonIndex() = default;
  MortonIndex(std::vector<uint64_t> sorted_codes, int depth)
      : codes_(std::move(sorted_codes)), depth_(depth) {}

  size_t size() const { return codes_.size(); }
  int depth() const { return depth_; }
  uint64_t code(size_t rank) const { return codes_[rank]; }
  // [begin, end) of the ranks in the level-`level` cell holding rank `rank`.
  std::pair<size_t, size_t> CellRange(size_t rank, int level) const;
  // The occupied cells at `level`, as rank ranges in order.
  std::vector<std::pair<uint32_t, uint32_t>> Cells(int level) const;

 private:
  std::vector<uint64_t> codes_;
  int depth_ = 0;
};

// A cell of one level of detail: its points' centroid, PCA normal and
// curvature (smallest eigenvalue over the sum), and its rank range.
struct LodCell {
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  float curvature = 1;
  uint32_t begin = 0, end = 0;  // Ranks in the octree's order.
};

class LinearOctree {
 public:
  // Builds over points[indices] (finite points) down to `depth`.
  static LinearOctree Build(const cloud::Points& points, const std::vector<uint32_t>& indices,
                            int depth);
  // The depth whose cells are closest to `cell` metres (at least 1).
  static int DepthForCell(const cloud::Points& points, const std::vector<uint32_t>& indices,
                          double cell);

  int depth() const { return index_.depth(); }
  double CellSize(int level) const;
  size_t size() const { return order_.size(); }
  // Point index (into the Build points) of each rank.
  const std::vector<uint32_t>& order() const { return order_; }
  const MortonIndex& index() const { return index_; }
  // The occupied cells at `level` with centroid and normal, in Morton order.
  // `keep`, when non-empty, is indexed by point index: only those points count.
  std::vector<LodCell> LevelOfDetail(const cloud::Points& points, int level,
                                     const std::vector<uint8_t>& keep = {}) const;
  // Morton code at full depth of a point (clamped into the root cube).
  uint64_t CodeOf(const Eigen::Vector3f& p) const;

 private:
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double size_ = 1;
  std::vector<uint32_t> order_;
  MortonIndex index_;
};

// Localized sampling (section IV-A): rank p1 uniform over the index, a level
// uniform in [min_level, index.depth() - 1], p2 and p3 uniform among the
// other items of p1's cell at that level. Returns false when that cell holds
// fewer than three items (the caller draws again).
bool SampleLocalized(const MortonIndex& index, int min_level, std::mt19937_64& rng,
                     std::array<uint32_t, 3>* sample);

// Interleaves the low 21 bits of x, y, z.
uint64_t MortonCode(uint32_t x, uint32_t y, uint32_t z);

}  // namespace percept::kitchen
