// An organized RGB-D frame as both methods of the rgbd-mrf paper see it:
// registered colour, 3D points in the camera's optical frame (x right, y
// down, z forward, metres; NaN where the sensor measured nothing), the
// pinhole intrinsics and the camera pose in the cloud's (world) frame.
//
// Classes of the paper's task (section IV-A): wall, ground, object. Label
// values everywhere in core/rgbd are indices into kClassNames; -1 is "no
// label" (no depth, or `unknown` from the MRF's confidence test).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::rgbd {

enum Class : int32_t { kWall = 0, kGround = 1, kObject = 2 };
constexpr int kNumClasses = 3;
inline const std::array<std::string, kNumClasses> kClassNames = {"wall", "ground", "object"};

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // Pixels.
};

struct Frame {
  cv::Mat color;   // CV_8UC3, BGR.
  cv::Mat points;  // CV_32FC3, optical frame, NaN holes.
  Intrinsics intrinsics;
  Eigen::Isometry3d camera_to_world = Eigen::Isometry3d::Identity();  // The cloud's sensor_origin.

  int width() const { return color.cols; }
  int height() const { return color.rows; }
  int ValidDepthPixels() const;
};

// A frame with its ground truth: a class index per pixel (row-major), -1 none.
struct LabeledFrame {
  Frame frame;
  std::vector<int32_t> truth;
  std::string source;  // For messages.
};

// From an organized cloud with x y z and rgb/rgba (packed B | G << 8 | R << 16).
// Points are taken to the optical frame with sensor_origin^-1 and the
// intrinsics fitted by least squares (u = fx x/z + cx, v = fy y/z + cy).
// INVALID_ARGUMENT when the cloud is unorganized, lacks a field, or has
// fewer than 100 points with depth ("no depth ...").
absl::StatusOr<Frame> FrameFromCloud(const cloud::PointCloud& cloud);

// From a colour image (CV_8UC3 BGR) and a depth image (CV_32FC1 metres or
// CV_16UC1 millimetres; 0 or NaN = none) of the same size. INVALID_ARGUMENT
// when the sizes disagree, the types are wrong, the intrinsics are not
// positive or no pixel has depth.
absl::StatusOr<Frame> FrameFromImages(
    const cv::Mat& color, const cv::Mat& depth, const Intrinsics& intrinsics,
    const Eigen::Isometry3d& camera_to_world = Eigen::Isometry3d::Identity());

// An organized cloud (x y z in the world frame, rgba, NaN holes) of a frame.
cloud::PointCloud FrameToCloud(const Frame& frame);

}  // namespace percept::rgbd
