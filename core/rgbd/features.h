// Region features of the rgbd-mrf paper (section III-E), one row per
// superpixel:
//   appearance (131-D): the 128-D SIFT descriptor (OpenCV) at the region's
//     morphological centre, upright, of keypoint size sift_size, scaled to
//     unit length, then the region's mean L, a, b divided by 100 and
//     multiplied by lab_weight;
//   shape (33-D): PCL's FPFH (fast point feature histogram, Rusu 2009) at
//     the 3D point of the morphological centre, over a radius of
//     shape_radius metres, on the frame's points subsampled by
//     surface_stride with integral-image normals. It replaces the paper's
//     496-D descriptor of [24] (not in PCL); each row is scaled to sum 1.
#pragma once

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/rgbd/frame.h"
#include "core/rgbd/superpixels.h"

namespace percept::rgbd {

constexpr int kAppearanceDim = 131;
constexpr int kShapeDim = 33;

struct FeatureOptions {
  // OpenCV keypoint size, pixels: the descriptor spans 4 x 4 cells of
  // 1.5 * sift_size pixels (48 px for 8), about three regions across.
  double sift_size = 8;
  double lab_weight = 1;       // Weight of the mean Lab against the unit SIFT vector.
  double shape_radius = 0.08;  // FPFH radius, metres.
  int surface_stride = 4;      // Pixel stride of the FPFH search surface.
  absl::Status Validate() const;
};

struct RegionFeatures {
  cv::Mat appearance;  // CV_32F, regions x 131.
  cv::Mat shape;       // CV_32F, regions x 33.
};

// The two halves (ComputeRegionFeatures runs both, in parallel), exposed
// for the stage benchmarks: regions x 131 and regions x 33, CV_32F.
cv::Mat AppearanceFeatures(const Frame& filled, const Superpixels& superpixels,
                           const FeatureOptions& options);
cv::Mat ShapeFeatures(const Frame& filled, const Superpixels& superpixels,
                      const FeatureOptions& options);

// On a hole-filled frame and its superpixels.
absl::StatusOr<RegionFeatures> ComputeRegionFeatures(const Frame& filled,
                                                     const Superpixels& superpixels,
                                                     const FeatureOptions& options);

}  // namespace percept::rgbd
