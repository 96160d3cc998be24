// Model matching (cascade paper, section V-B): ICP of an object's point
// model M onto the scan points D found by ray casting. Each iteration
// pairs every model point with its closest data point (kd-tree) within a
// distance limit (w = 1 inside, 0 outside) and solves equation (1) in
// closed form (Eigen::umeyama: Horn's quaternion optimum). The limit
// shrinks geometrically from max_distance to min_distance so that a rough
// initial pose from the detection is pulled in before the final fit.
#pragma once

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"

namespace percept::localize {

struct IcpOptions {
  int iterations = 60;         // [1, 10000].
  double max_distance = 0.5;   // Correspondence limit at the start, metres, > 0.
  double min_distance = 0.03;  // ... at the end, (0, max_distance].
  double shrink = 0.85;        // Limit factor per iteration, (0, 1].
  double tolerance = 1e-6;  // Stop when the update moves no point more than this (m) at the floor.
  int min_pairs = 6;        // Fewer pairs: FAILED_PRECONDITION.
  bool upright = false;     // Only a yaw and a translation (objects standing on the floor).
  // With upright: the height is kept too (yaw and a horizontal shift
  // only), for an object whose base is known to stand on a known floor.
  bool keep_height = false;
  // Minimise the distances to the target's tangent planes (linearised
  // least squares per iteration: 6 DoF, or with upright the yaw and the
  // translation, horizontal with keep_height) where the target has normals
  // (IcpTarget with normals); else point to point.
  bool point_to_plane = false;
  absl::Status Validate() const;
};

struct IcpResult {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // data <- model.
  int iterations = 0;
  int pairs = 0;       // In the last iteration.
  double rms = 0;      // Of the last pairs, metres.
  double fitness = 0;  // Share of model points paired in the last iteration.
  bool converged = false;
};

// Aligns `model` to `data` starting from `initial` (data <- model).
absl::StatusOr<IcpResult> Icp(const cloud::Points& model, const cloud::Points& data,
                              const Eigen::Isometry3d& initial, const IcpOptions& options,
                              const CancelToken& cancel = {});

}  // namespace percept::localize
