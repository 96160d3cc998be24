// Applying cascades (cascade paper, section IV-E): the base window slides
// from top left to bottom right over an image pyramid (the image scaled
// by 1 / f for f = 1, scale_factor, scale_factor^2, ... while the window
// fits; windows step 2 pixels below f = 2 and 1 pixel from there, the scheme
// of cv::CascadeClassifier::detectMultiScale, so an exported cascade finds
// the same windows; like it, a window rejected by the first stage skips
// the next position), and the accepted windows are grouped
// (cv::groupRectangles: clusters of at least min_neighbors + 1 similar
// rects become their average).
//
// Depth and reflectance cascades of one class are combined as a logical
// AND, either serially (default): a detection of the first cascade counts
// when one of the second overlaps it (intersection over union >=
// joint_overlap; the box is their average), or interleaved per window
// (joint_per_window): a window counts when both cascades accept it in their
// images; the paper names both.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/localize/cascade.h"

namespace percept::localize {

struct DetectOptions {
  double scale_factor = 1.1;  // > 1.
  int min_neighbors = 2;      // >= 0; 0 keeps every window (no grouping).
  double group_eps = 0.2;     // cv::groupRectangles' eps (OpenCV's value).
  cv::Size min_size{0, 0};    // Detections smaller than this are not searched.
  cv::Size max_size{0, 0};    // {0, 0}: the image size.
  int threads = 2;            // [1, 64].
  bool joint_per_window = false;
  double joint_overlap = 0.4;  // (0, 1].
  absl::Status Validate() const;
};

struct Detection {
  cv::Rect box;       // Pixels of the image searched.
  int neighbors = 0;  // Windows grouped into it.
};

// One cascade on one CV_8UC1 image.
absl::StatusOr<std::vector<Detection>> Detect(const Cascade& cascade, const cv::Mat& image,
                                              const DetectOptions& options);

// The joint cascade: `a` on image_a AND `b` on image_b (same size, same
// base window).
absl::StatusOr<std::vector<Detection>> DetectJoint(const Cascade& a, const cv::Mat& image_a,
                                                   const Cascade& b, const cv::Mat& image_b,
                                                   const DetectOptions& options);

// The accepted windows before grouping (what tests compare with OpenCV's
// detectMultiScale at min_neighbors 0).
absl::StatusOr<std::vector<cv::Rect>> DetectWindows(const Cascade& a, const cv::Mat& image_a,
                                                    const Cascade* b, const cv::Mat* image_b,
                                                    const DetectOptions& options);

}  // namespace percept::localize
