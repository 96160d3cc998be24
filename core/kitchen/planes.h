// Planar decomposition of a registered scan, Z up (kitchen CRF paper,
// section IV-A). The multi-LoD scheme: a linear octree over the points; at a
// coarse level of detail (cells of coarse_cell metres) PCL's RMSAC fits
// planes to the cells' centroids with localized sampling (octree.h) and the
// cells' normals rejecting candidates (PCL's normal-plane model); each
// plane is then refined level by level (centroids of the finer levels near
// it, refit) and finally on the original points. A second round runs on
// the points no plane took. Planes are split into horizontal (normal within
// orientation_tolerance_deg of Z) and vertical (normal within that of the
// XY plane); others are dropped.
//
// DecomposePlanesRansac is the baseline the paper improves on: PCL's plain
// RANSAC plane segmentation on all points, one plane after another.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"

namespace percept::kitchen {

struct PlaneOptions {
  double coarse_cell = 0.05;       // Cell edge of the RMSAC level of detail, metres.
  int refine_levels = 1;           // Finer levels refined on before the points.
  double coarse_distance = 0.015;  // RMSAC inlier distance of centroids, metres.
  double point_distance = 0.012;   // Inlier distance of the original points, metres.
  // Weight of the normal angle (radians) against distance in the normal-plane
  // model (PCL setNormalDistanceWeight), [0, 1].
  double normal_weight = 0.1;
  // A sample whose cell normals deviate more than this from the plane
  // through it is rejected before scoring, degrees.
  double sample_normal_deg = 15;
  // Points count for a plane when their fine cell normal is within this
  // angle of it (or that cell is not planar), degrees.
  double point_normal_deg = 30;
  double orientation_tolerance_deg = 10;  // Horizontal / vertical split, degrees.
  int max_planes = 60;                    // Per round.
  int min_plane_cells = 12;               // A plane needs this many coarse cells.
  int min_plane_points = 300;             // And this many points.
  int max_iterations = 400;               // RMSAC iterations per plane.
  int rounds = 2;                         // Rounds on the leftovers.
  bool localized_sampling = true;         // false: uniform sampling (for comparison).
  uint64_t seed = 1;
  absl::Status Validate() const;
};

enum class Orientation : uint8_t { kHorizontal = 0, kVertical = 1 };

struct Plane {
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // Unit; +Z for horizontal planes.
  float d = 0;                                        // normal . p + d = 0.
  Orientation orientation = Orientation::kHorizontal;
  std::vector<uint32_t> inliers;  // Cloud indices.
  float Distance(const Eigen::Vector3f& p) const { return normal.dot(p) + d; }
};

struct PlaneDecomposition {
  std::vector<Plane> planes;
  std::vector<int32_t> plane_of_point;  // Per cloud point: plane index or -1.
  int iterations = 0;                   // RMSAC / RANSAC iterations in all.
  double seconds = 0;
};

// The multi-LoD decomposition. INVALID_ARGUMENT for bad options or fewer
// than min_plane_points finite points; CANCELLED when `cancel` fires.
absl::StatusOr<PlaneDecomposition> DecomposePlanes(const cloud::Points& points,
                                                   const PlaneOptions& options,
                                                   const CancelToken& cancel = {});

// The baseline: pcl::SACSegmentation (SACMODEL_PLANE, RANSAC, threshold
// point_distance, max_iterations) on all remaining points, repeated while a
// plane has min_plane_points inliers (at most max_planes * rounds planes).
absl::StatusOr<PlaneDecomposition> DecomposePlanesRansac(const cloud::Points& points,
                                                         const PlaneOptions& options,
                                                         const CancelToken& cancel = {});

// Planes of `a` with at least min_points inliers that have a plane in `b`
// within max_angle_deg and max_offset metres; for "same planes" checks.
struct PlaneMatch {
  int compared = 0, matched = 0;
};
PlaneMatch MatchPlanes(const PlaneDecomposition& a, const PlaneDecomposition& b, int min_points,
                       double max_angle_deg = 5, double max_offset = 0.03);

}  // namespace percept::kitchen
