// Region growing on the planes of a decomposition (kitchen CRF paper,
// section IV-B): each plane's inliers are split into connected regions.
// The work is done on leaves - square cells on the plane, the octree
// leaves of the paper's shortcut, so a leaf's points always join a region
// together. Boundary leaves (a free neighbour leaf: a gap of at least 90
// degrees around it, PCL's boundary criterion at leaf level) act as
// stoppers of "infinite curvature": they join a region but never grow it.
// Bad regions - more boundary than interior points, or fewer than
// min_region_points - are removed.
//
// Our addition to the paper: points seen through the plane just behind it
// (the carcass behind the gaps between coplanar cupboard and drawer fronts)
// block the leaves within stopper_radius, so coplanar fronts become
// separate regions; where the gap was seen only in patches, a vertical
// region is split along the line those points cover (split_coverage).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"
#include "core/kitchen/planes.h"

namespace percept::kitchen {

struct RegionOptions {
  // Leaf edge: the smallest of 1, 1.5, 2, 3, 4, 6, 8, 12, 16 x min_leaf (metres) whose
  // median occupied leaf holds min_leaf_points points (adapts to the scan).
  double min_leaf = 0.01;
  int min_leaf_points = 3;
  // Stoppers: points between stopper_min and stopper_depth metres behind the
  // plane block the leaves within stopper_radius metres on it.
  // stopper_depth <= stopper_min disables them.
  double stopper_min = 0.012;
  double stopper_depth = 0.05;
  double stopper_radius = 0.03;
  int min_region_points = 150;
  // A vertical region is split along a line across it where the stoppers
  // cover at least split_coverage of its extent along the line (2 cm
  // cells) - a gap seen only in patches, which the stoppers do not close;
  // pieces are at least min_split_piece metres across. 0 disables.
  double split_coverage = 0.5;
  double min_split_piece = 0.1;
  absl::Status Validate() const;
};

struct Region {
  int plane = -1;  // Index into PlaneDecomposition::planes.
  Orientation orientation = Orientation::kHorizontal;
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // The plane's.
  float d = 0;
  double leaf = 0;                 // Leaf edge used, metres.
  std::vector<uint32_t> points;    // Cloud indices (sorted), interior and boundary.
  std::vector<uint32_t> boundary;  // Those in boundary leaves (sorted).
};

struct RegionStats {
  int grown = 0, removed_bad = 0, removed_small = 0;
};

// Regions of every plane, in plane order; CANCELLED when cancelled,
// INVALID_ARGUMENT when the decomposition does not fit the points.
absl::StatusOr<std::vector<Region>> GrowRegions(const cloud::Points& points,
                                                const PlaneDecomposition& planes,
                                                const RegionOptions& options,
                                                const CancelToken& cancel = {},
                                                RegionStats* stats = nullptr);

// Two unit vectors spanning the plane of `normal`: for vertical planes u is
// horizontal (along the face) and v = normal x u points up.
void PlaneAxes(const Eigen::Vector3f& normal, Eigen::Vector3f* u, Eigen::Vector3f* v);

}  // namespace percept::kitchen
