// Rendering a laser scan into images (cascade paper, section IV-A): the
// points are projected by virtual pinhole cameras placed in the laser's
// origin, so every point is seen from where it was measured and no point
// occludes another falsely; each point is enlarged to a square splat to
// close the gaps between scan lines, nearest range wins (z-buffer).
//
// Projection. Camera k looks along the laser's x axis turned by yaw_deg
// about the laser's z axis (left positive) and by pitch_deg about the
// turned y axis (up positive). Optical frame x right, y down, z forward;
// pixel (u, v) = (f x/z + cx, f y/z + cy) with f = (width / 2) / tan(hfov / 2)
// and the principal point at the image centre (square pixels). Pixel
// (u, v) covers [u - 0.5, u + 0.5) x [v - 0.5, v + 0.5).
//
// Images per camera: `range` (CV_32F, metres from the laser origin, 0 where
// no point), `reflectance` (CV_32F, the scan's reflectance field, 0 where
// none), `point` (CV_32S, index of the point drawn at the pixel, -1 none)
// and their 8-bit forms for the cascades: depth grey = 255 (1 - (r -
// near) / (far - near)) clamped to [1, 255] (near is bright, 0 = no
// return); reflectance grey = 255 min(1, reflectance / reflectance_scale).
// Several cameras with different yaws and apex angles (hfov) give the
// detector several views of every object, as the paper does to keep the
// hit rate up.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::localize {

struct VirtualCamera {
  double yaw_deg = 0;    // About the laser's z axis, left positive, (-180, 180].
  double pitch_deg = 0;  // Up positive, [-80, 80].
  double hfov_deg = 60;  // Apex angle across the width, (1, 170).
  int width = 256;       // Pixels, [16, 4096].
  int height = 256;

  absl::Status Validate() const;
  double focal() const;  // Pixels.
};

struct RenderOptions {
  // Default: four 60-degree cameras that together cover a 180-degree scan
  // with 15 degrees of overlap (the paper's "several off-screen rendered
  // images"), 0.23 degrees per pixel at the centre.
  std::vector<VirtualCamera> cameras = DefaultCameras();
  int splat_radius = 1;            // Half side of a point's square, pixels, [0, 8].
  double near = 0.3;               // Depth grey scale, metres, 0 < near < far.
  double far = 10.0;               // Points beyond are not drawn.
  double reflectance_scale = 1.0;  // Reflectance drawn white, > 0.

  static std::vector<VirtualCamera> DefaultCameras();
  absl::Status Validate() const;
};

struct RenderedView {
  VirtualCamera camera;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();  // Optical frame.
  cv::Mat range;                                                        // CV_32F metres, 0 = none.
  cv::Mat reflectance;   // CV_32F, 0 = none (also when the scan has no reflectance).
  cv::Mat point;         // CV_32S point index, -1 = none.
  cv::Mat depth8;        // CV_8U grey (see above).
  cv::Mat reflectance8;  // CV_8U grey.

  // Pixel of a world point; false when behind the camera.
  bool Project(const Eigen::Vector3d& world, Eigen::Vector2d* pixel, double* depth) const;
};

// The laser frame: `cloud.sensor_origin` (world <- laser).
// INVALID_ARGUMENT for bad options or a cloud without x y z; a cloud
// without a `reflectance` (or `intensity`) field renders reflectance 0
// unless `require_reflectance`, then INVALID_ARGUMENT naming the field.
absl::StatusOr<std::vector<RenderedView>> Render(const cloud::PointCloud& cloud,
                                                 const RenderOptions& options,
                                                 bool require_reflectance = false);

// Same from points and per-point reflectance (empty: none), laser pose given.
absl::StatusOr<std::vector<RenderedView>> RenderPoints(const cloud::Points& points,
                                                       const std::vector<float>& reflectance,
                                                       const Eigen::Isometry3d& world_from_laser,
                                                       const RenderOptions& options);

// Ray casting through an image box (section V-A): indices of the points
// whose projection in `view` falls inside `box` (pixels) and that lie
// within `depth_margin` metres behind (and half that in front of) the first
// quartile of the ranges drawn in the box's central third (the object's
// surface; 0: no depth limit).
std::vector<int> PointsInBox(const cloud::Points& points, const RenderedView& view,
                             const cv::Rect& box, double depth_margin);

}  // namespace percept::localize
