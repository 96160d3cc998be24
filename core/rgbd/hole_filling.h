// Depth hole filling (rgbd-mrf paper, section III-A, after Levin et al.'s
// least-squares colourization as used for NYU Depth): the missing depths z
// minimize sum_(i~j) w_ij (z_i - z_j)^2 over 4-neighbour pairs, measured
// depths held fixed, with colour affinities w_ij = max(exp(-|c_i - c_j|^2 /
// (2 sigma^2)), min_weight) (c in [0, 1] BGR), so depth is interpolated
// smoothly and stops at colour edges. The normal equations (one row per
// missing pixel) are solved by preconditioned conjugate gradients from a
// push-pull pyramid initial guess. Filled pixels get 3D points by
// back-projection through the frame's intrinsics.
#pragma once

#include "absl/status/statusor.h"
#include "core/rgbd/frame.h"

namespace percept::rgbd {

struct HoleFillingOptions {
  double color_sigma = 0.05;  // Affinity scale in colour units [0, 1].
  double min_weight = 1e-3;   // Keeps every hole connected to its boundary.
  int max_iterations = 300;   // Conjugate gradient iterations.
  double tolerance = 1e-4;    // Relative residual.
  absl::Status Validate() const;
};

struct FilledFrame {
  Frame frame;     // Every pixel has a point.
  cv::Mat filled;  // CV_8UC1, 255 where the depth was interpolated.
  int holes = 0;   // Pixels filled.
  int iterations = 0;
};

// INVALID_ARGUMENT for bad options or a frame without depth.
absl::StatusOr<FilledFrame> FillDepthHoles(const Frame& frame, const HoleFillingOptions& options);

}  // namespace percept::rgbd
