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
// Grouping (`grouping`): kOpenCv is cv::groupRectangles: clusters of
// similar rects (cv::SimilarRects with group_eps, joined transitively by
// cv::partition) of more than min_neighbors windows become the average of
// their rects, and a cluster lying inside another (within group_eps of its
// size) is dropped when the other has more windows (> max(3, its count))
// or it has fewer than 3; min_neighbors 0 keeps every window ungrouped, as
// OpenCV. kArea: the same clusters and rules, but the average weighs each
// window by its area: the detector tests windows on a grid whose spacing
// grows with the scale, so a cluster spanning scales holds far more small
// windows (often parts of the object, such as a chair's legs and seat)
// than large ones, and the plain average comes out too small; weighting by
// area gives each scale its share of the image instead of its window
// count. With kArea, min_neighbors 0 keeps clusters of one window (grouped,
// not raw). kMode: no transitive clusters; each window scores the summed
// area of the windows similar to it, and from the best scoring window down,
// a window not yet taken and its similar windows not yet taken become one
// detection (their area-weighted average; more than min_neighbors windows,
// and not lying mostly inside an earlier detection): a chain of windows
// from a whole chair down to its legs no longer averages into a box too
// small for either.
//
// Depth and reflectance cascades of one class are combined as a logical
// AND, either serially (default): a detection of the first cascade counts
// when one of the second overlaps it (intersection over union >=
// joint_overlap; the box is their average; the second cascade is not run
// where the first found nothing, and by default only in the rows of the
// first's detections), or interleaved per window
// (joint_per_window): a window counts when both cascades accept it in their
// images (or, joint_similar, when the other cascade accepts a similar
// window: the two cascades seldom fire on the very same window of the
// pyramid); the paper names both.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/localize/cascade.h"

namespace percept::localize {

enum class Grouping { kOpenCv, kArea, kMode };

struct DetectOptions {
  double scale_factor = 1.1;  // > 1.
  int min_neighbors = 2;      // >= 0; 0 keeps every window (no grouping).
  double group_eps = 0.2;     // cv::groupRectangles' eps (OpenCV's value).
  Grouping grouping = Grouping::kOpenCv;
  // Stages of each cascade used (the paper's Table I reports the "number
  // of stages used for classification"): the first max_stages; 0: all.
  int max_stages = 0;
  cv::Size min_size{0, 0};  // Detections smaller than this are not searched.
  cv::Size max_size{0, 0};  // {0, 0}: the image size.
  int threads = 2;          // [1, 64].
  // true: windows at every pixel of every scale and no skip after a
  // first-stage rejection (not OpenCV's scheme: more windows on small,
  // far objects, about 2.5 times the work); false: as cv::CascadeClassifier.
  bool dense = false;
  bool joint_per_window = false;
  // With joint_per_window: windows of the two cascades pair when similar
  // (cv::SimilarRects at group_eps: every side within group_eps of the
  // window's size) instead of identical; the windows of both cascades
  // that have a partner are grouped together. With dense, the second
  // cascade is run only where its window would be similar to one of the
  // first's (the same windows, about 40 % less detection work).
  bool joint_similar = false;
  double joint_overlap = 0.4;  // (0, 1].
  // Serial AND: the second cascade searches only the rows of windows that
  // meet the rows of the first's detections (each widened by half its
  // height; every searched row as in the whole search); false: the whole
  // image.
  bool joint_rows_only = true;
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

// Groups accepted windows as Detect does (see `grouping` above).
std::vector<Detection> GroupWindows(std::vector<cv::Rect> windows, const DetectOptions& options);

// The accepted windows before grouping (what tests compare with OpenCV's
// detectMultiScale at min_neighbors 0).
absl::StatusOr<std::vector<cv::Rect>> DetectWindows(const Cascade& a, const cv::Mat& image_a,
                                                    const Cascade* b, const cv::Mat* image_b,
                                                    const DetectOptions& options);

}  // namespace percept::localize
