// The paper's world frame for a real scan (kitchen CRF paper, section IV:
// "the resultant point data model is transformed into the world coordinate
// frame, with the Z-axis pointing upwards") when the scan is not registered
// that way, and the scan's point spacing.
//
// The up direction. Assumption: indoor scenes are mostly planar and
// axis-aligned (the paper's EGI, Fig. 5), and the sensor stands above the
// largest horizontal surface it sees (a floor, or the table of a tabletop
// view), and horizontal surfaces come in parallel sets (floor, table,
// ceiling, shelves). The largest planes are fitted (PCL RANSAC on a
// voxel-downsampled copy), their normals taken from the points (PCA) and
// oriented towards the sensor (the origin of the scan's frame; a sensor sees
// a surface's front), and grouped into parallel sets (within parallel_deg).
//  - When a set lies within prior_tolerance_deg of the frame's +Z, the scan
//    is already about Z up (a registered map, a robot's odometry frame): up
//    is the largest such set's normal (removes a small tilt).
//  - Otherwise the scan is in a sensor frame: up is the sensor-facing normal
//    of the set with the most inliers (in a tabletop view the table and the
//    floor below it; a box side or wall there is a smaller set).
// Then z is shifted so that the floor_quantile lowest points lie at 0 (the
// floor, where one is seen; with none, heights are relative to the lowest
// surface and a table may be taken for a floor).
#pragma once

#include <string>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::kitchen {

struct WorldFrameOptions {
  double voxel = 0.02;              // Downsampling for the plane fits, metres.
  double plane_distance = 0.02;     // RANSAC inlier distance, metres.
  int max_planes = 6;               // Largest planes fitted.
  double min_plane_share = 0.05;    // Of the downsampled points.
  double parallel_deg = 10;         // Normals this close are one parallel set.
  double prior_tolerance_deg = 15;  // A set this near +Z: already about Z up.
  double floor_quantile = 0.005;    // Lowest points put at z = 0.
  absl::Status Validate() const;
};

struct WorldFrame {
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();  // world <- scan.
  float z_offset = 0;                                      // Added after rotating.
  Eigen::Vector3f up = Eigen::Vector3f::UnitZ();           // In the scan frame.
  bool sensor_frame = false;  // Up came from the largest plane, not from +Z.
  double tilt_deg = 0;        // Angle between up and the frame's +Z.
  std::string Describe() const;
};

// INVALID_ARGUMENT for bad options or when fewer than 100 points are finite
// or no plane is found.
absl::StatusOr<WorldFrame> EstimateWorldFrame(const cloud::Points& points,
                                              const WorldFrameOptions& options = {});
cloud::Points ToWorldFrame(const cloud::Points& points, const WorldFrame& frame);

// The median distance of a point to its nearest neighbour (over up to
// `samples` points spread over the cloud; neighbours farther than 5 cm count
// as 5 cm), metres; 0 with < 2 finite points.
double PointSpacing(const cloud::Points& points, int samples = 4000);

}  // namespace percept::kitchen
