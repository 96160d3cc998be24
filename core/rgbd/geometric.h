// The geometric baseline of the rgbd-mrf paper (section IV-B): semantic
// segmentation into wall / ground / object from distances alone, no
// training. On the frame's points in the world frame:
//   1. a voxel grid of voxel_size (2 cm) and statistical outlier removal on
//      the voxels (the paper filters first and then resamples; filtering the
//      ~20x fewer voxels gives the same outliers at a fraction of the cost;
//      PCL's criterion, the k nearest neighbours found exactly in the grid
//      instead of a k-d tree);
//   2. ground: voxels within ground_distance of the calibrated ground plane
//      whose normal is within ground_normal_deg of its normal;
//   3. walls: planes found by iterated RANSAC with normals perpendicular to
//      the ground normal ("parallel to the ground"); the connected pieces of
//      their inliers (within wall_distance) with at least wall_min_area m^2
//      of voxels are walls and go, unless the plane has voxels behind it
//      (walls bound the room; a slice through furniture fronts does not);
//   4. objects: the rest, projected on the ground plane and grouped by
//      Euclidean region growing (cluster_tolerance); inside each group
//      horizontal planes are found and processed from the highest down, the
//      points above each plane grouped again into separate segments.
// Normals come from the organized frame (PCL integral-image normals,
// averaged per voxel); groups are 8-connected cells of cluster_tolerance
// (wall pieces: wall_cluster_tolerance) on the ground (wall) plane.
// Every pixel with depth takes its voxel's class (outlier voxels the class
// of the nearest kept voxel). Furniture belongs to the object class (the
// paper's database: desks, shelves and suitcases objects stand on are
// objects).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/rgbd/frame.h"

namespace percept::rgbd {

struct GeometricOptions {
  double voxel_size = 0.02;     // Metres (the paper's 2 cm).
  int outlier_neighbours = 8;   // Statistical outlier removal: k and
  double outlier_stddev = 2.5;  // the mean-distance threshold in sigmas.
  // Calibrated ground plane n . p + d = 0 in the world frame of the cloud
  // (a, b, c, d; (a, b, c) the upward normal). Default: z = 0 with z up,
  // the world frame of core/sim.
  Eigen::Vector4d ground_plane{0, 0, 1, 0};
  // No calibration (e.g. tabletop data in the camera frame): the plane is
  // estimated per frame as the largest RANSAC plane whose normal lies
  // within ground_search_deg of `up` (world frame).
  bool estimate_ground = false;
  Eigen::Vector3d up{0, 0, 1};
  double ground_search_deg = 60;
  double ground_distance = 0.04;  // Metres from the plane.
  double ground_normal_deg = 30;  // Normal to plane normal.
  double normal_smoothing = 10;   // Integral-image normal smoothing window, pixels.
  int normal_stride = 1;          // Normals on every normal_stride-th pixel (2: 4x less work).
  double wall_distance = 0.04;    // RANSAC inlier distance and removal band, metres.
  double wall_angle_deg = 8;      // Wall normal off horizontal, at most.
  // A plane with more voxels behind it (seen from the camera, beyond twice
  // wall_distance) than this share of its inliers is no wall: walls bound the room.
  double wall_behind_share = 0.05;
  double wall_min_area = 0.6;  // m^2 of voxels (inliers * voxel_size^2) of a connected piece.
  double wall_cluster_tolerance = 0.1;  // Metres: gaps that split a plane into pieces.
  int max_walls = 8;
  double cluster_tolerance = 0.05;  // Region growing on the ground projection, metres.
  int min_cluster_voxels = 3;       // Smaller groups are still objects, but no segment.
  double plane_distance = 0.015;    // Horizontal support planes inside an object group.
  double plane_angle_deg = 10;
  int min_plane_voxels = 60;

  absl::Status Validate() const;
};

// Seconds of each stage of one SegmentGeometric call (wall clock);
// `outliers` runs the outlier removal and the normals side by side.
struct GeometricSeconds {
  double voxels = 0, outliers = 0, ground = 0, walls = 0, objects = 0, pixels = 0;
  double Total() const { return voxels + outliers + ground + walls + objects + pixels; }
};

struct GeometricResult {
  // Per pixel (row-major): class index (frame.h), -1 without depth.
  std::vector<int32_t> labels;
  // Per pixel: segment id (0 ground, then walls, then objects), -1 none.
  std::vector<int32_t> segments;
  Eigen::Vector4d ground_plane = Eigen::Vector4d::Zero();
  int walls = 0, objects = 0;
  int voxels = 0, outliers = 0;
  GeometricSeconds seconds;
};

// INVALID_ARGUMENT for bad options or when estimate_ground finds no plane;
// CANCELLED when `cancel` fires.
absl::StatusOr<GeometricResult> SegmentGeometric(const Frame& frame,
                                                 const GeometricOptions& options,
                                                 const CancelToken& cancel = {});

}  // namespace percept::rgbd
