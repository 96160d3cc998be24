// Object features of the bln paper, section VI, for the candidates of a
// Segmentation: the 3D attributes of VI-A, the components with their
// pairwise relations, ellipses found in the colour image (VI-B) and the
// temperature against the table's (VI-C).
//
// Attribute names (ObjectFeatures::attributes; lengths metres, angles
// degrees, shares in [0, 1]):
//   normal_angle        mean angle of the point normals to the table normal
//   max_height, mean_height   distance of the points from the table plane
//   ray_height          a low-confidence region's height read from its rays
//                       (ObjectCandidate::ray_height; absent otherwise)
//   surface_height      a low-confidence region's height from its weak glass-
//                       surface returns above the table near its centre (90th
//                       percentile within 6 cm; absent otherwise): glass
//                       0.08-0.14 m, a glass bottle 0.16-0.23 m on the
//                       training scenes (not in the paper)
//   base_area           m^2: occupied leaves of an octree (octree_leaf) over the
//                       points projected onto the table
//   volume              m^3: sum over those cells of the highest point above them
//   density             points per litre of volume
//   longness, wideness, thickness   principal standard deviations, each over
//                       their sum (largest first)
//   facet_share         share of the side points (a quarter to 0.6 of the
//                       height) whose normal azimuth lies within 15 degrees of
//                       two perpendicular directions: a box's faces ~0.9, a
//                       cylinder's side ~0.45 (opaque objects over 3 cm only)
//   top_width_ratio     width across the view of the top quarter over that of
//                       the side band: a bottle's neck ~0.45, a box or mug ~0.9
//                       (opaque objects over 3 cm only)
//   above_share, below_share  points with positive / negative height
//   near_share, shadow_share  points labeled near / shadow
//   zero_confidence_share, low_confidence_share   confidence 0 / below 1 % of
//                       the cloud's maximum (absent without a confidence field)
//   outside_components, near_components, shadow_components   counts
//   ellipses            ellipses kept in the colour image (absent without colour)
//   temperature_difference   K: object mean minus table mean (absent without
//                       thermal data)
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"
#include "core/tabletop/segmentation.h"

namespace percept::tabletop {

// A pinhole camera image registered to the cloud.
struct CameraImage {
  cv::Mat image;  // Colour: CV_8UC3 BGR. Thermal: CV_32FC1 (kelvin or Celsius).
  double fx = 0, fy = 0, cx = 0, cy = 0;  // Pixels.
  Eigen::Isometry3d camera_in_cloud =
      Eigen::Isometry3d::Identity();  // Optical frame
                                      // (x right, y down, z forward).
  // Checks the intrinsics are positive and the image non-empty of the type above.
  absl::Status Validate(bool thermal) const;
};

struct SceneImages {
  std::optional<CameraImage> color;    // Without: an organized cloud's rgb/rgba, if any.
  std::optional<CameraImage> thermal;  // Without: the cloud's `temperature` field, if any.
};

struct FeatureOptions {
  double octree_leaf = 0.01;           // Metres, base area and volume cells.
  int normal_neighbours = 12;          // k of the normal estimation (on <= 3000 points).
  double low_confidence = 0.01;        // Share of the maximum confidence.
  double same_level = 0.02;            // Metres: centroids closer in height are `same` level.
  double same_depth = 0.02;            // Metres: closer in range are `same` depth.
  int dilate_pixels = 3;               // Dilation of the projected cluster mask.
  int min_ellipse_points = 25;         // Edge pixels of a contour to fit an ellipse.
  double min_ellipse_axis = 4;         // Pixels, semi-minor axis at least.
  double max_ellipse_residual = 0.12;  // Mean |(x/a)^2 + (y/b)^2 - 1| of the contour.
  double max_tilt_error_deg = 25;      // Circle-on-table consistency (see features.cc).
  // Contours are also cut at corners (turns of more than max_arc_turn_deg)
  // into arcs fitted on their own; an ellipse must be covered by its points
  // over at least min_arc_coverage of its circumference.
  double max_arc_turn_deg = 45;
  double min_arc_coverage = 0.25;
  int max_ellipses = 6;  // Per object, the largest kept.
  // Relations of the main component to at most this many others, the
  // largest (0: to all). Each relation is one more factor of the same
  // object's evidence: an object split into many small parts (a textured
  // box's stripes, a noisy plate) would otherwise outvote its attributes.
  // 3 chosen on the validation scenes with 25-degree smooth components
  // (full model overall / objects; ray height on: all 0.767 / 0.836, 1
  // 0.780 / 0.856, 2 0.784 / 0.862; off: 2 0.798 / 0.862, 3 0.801 / 0.867).
  int max_relations = 3;
  absl::Status Validate() const;
};

struct ComponentFeatures {
  PointRole role = PointRole::kOther;
  size_t points = 0;
  double height = 0;  // Centroid height above the table, metres.
  double range = 0;   // Centroid distance from the sensor, metres.
};

struct Ellipse {
  double ratio = 0;     // Radius-distance ratio r / d of the circle = a / f.
  double tilt_deg = 0;  // Circle plane against the image plane: acos(b / a).
  double center_u = 0, center_v = 0, a = 0, b = 0, angle_deg = 0;  // In the colour image.
};

// Relations (VI-A) of an object's main (largest) component `first` to each
// other component `second`: the first's centroid is
// above / below / at the same level as the second's (same_level), and in
// front of / behind / at the same depth as it from the viewpoint (same_depth).
struct ComponentRelation {
  int first = 0, second = 0;  // Indices into ObjectFeatures::components.
  std::string level;          // "above", "below", "same".
  std::string depth;          // "front", "behind", "same".
};

struct ObjectFeatures {
  std::map<std::string, double> attributes;
  // Discrete attributes, name -> value (the model's listed domains, no EM):
  //   appearance   "low_confidence" for a low-confidence region (an object
  //                seen through pass-through and displaced returns: glass,
  //                a glass bottle), else "opaque" (also without confidence)
  std::map<std::string, std::string> labels;
  std::vector<ComponentFeatures> components;  // Order of ObjectCandidate::components.
  std::vector<ComponentRelation> relations;
  std::vector<Ellipse> ellipses;
};

// One ObjectFeatures per seg.objects entry. INVALID_ARGUMENT for bad
// options or images (Validate), an image whose pixel type is wrong.
absl::StatusOr<std::vector<ObjectFeatures>> ComputeFeatures(const cloud::PointCloud& cloud,
                                                            const Segmentation& seg,
                                                            const SceneImages& images,
                                                            const FeatureOptions& options);

// The pinhole intrinsics of an organized cloud in its own (camera) frame,
// fitted by least squares to u = fx x / z + cx, v = fy y / z + cy over its
// valid pixels; nullopt when fewer than 100 are valid or it is not organized.
std::optional<CameraImage> OrganizedColorImage(const cloud::PointCloud& cloud,
                                               const cloud::Points& points);

}  // namespace percept::tabletop
