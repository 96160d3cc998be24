// Pictures of point clouds for people: `percept render`, `percept label
// --png` and the README's figure.
//
// The camera orbits the cloud's centre: it looks down `elevation_deg` from
// the horizon, from the side of the cloud's long horizontal axis (found by
// PCA of x, y) turned by `azimuth_deg`, and its perspective view is scaled to
// fill the image. Points are splatted as small squares through a z-buffer
// (nearer points larger) and shaded with eye-dome lighting, which darkens
// pixels that lie behind their neighbours, so that shapes read without
// normals. Labeled points are coloured per class with a fixed palette and a
// legend; unlabeled clouds are coloured by height with a colour bar.
// Robust bounds (0.5 and 99.5 percentiles) keep stray points from shrinking
// the view. Linear in the number of points.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::render {

struct Options {
  int width = 1600;          // Pixels. The height follows the view's aspect,
  double min_aspect = 0.45;  // clamped to [min_aspect, max_aspect] x width.
  double max_aspect = 0.85;
  double elevation_deg = 35;  // Camera pitch below the horizon, (0, 90].
  double azimuth_deg = 30;    // Yaw away from facing the long axis side-on.
  double field_of_view_deg = 40;
  int near_point_px = 3;    // Splat side of the nearest points; the
  int far_point_px = 2;     // farthest get far_point_px.
  double edl_strength = 6;  // Eye-dome lighting; 0 turns it off.
  bool legend = true;

  absl::Status Validate() const;  // Names the first bad field.
};

// Class index per point (-1: unlabeled, drawn grey) and the class names.
struct Classes {
  std::vector<int32_t> labels;
  std::vector<std::string> names;
};

// BGR colour of class k: a colour meaning the class where the name is a
// common one (ground, vegetation, facade, pole, wire, table, ...), otherwise
// the k-th colour of a fixed palette of distinct colours.
cv::Vec3b ClassColor(int k, const std::string& name);

// Renders the points with class colours, or by height when `classes` is
// null. Errors on no finite point or labels.size() != points.size().
absl::StatusOr<cv::Mat> Render(const cloud::Points& points, const Classes* classes,
                               const Options& options = {});

// Writes a PNG; errors name the path.
absl::Status WritePng(const cv::Mat& image, const std::string& path);

}  // namespace percept::render
