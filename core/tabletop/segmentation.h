// Support plane and object segmentation of a tabletop view (bln paper,
// section V): the table by robust plane fitting, its inliers T and convex
// boundary, the points above it by polygonal prism, the object points
// labeled `outside`, `near` or `shadow` (amplitude-space region growing with
// thresholds estimated from the table, equation (1)), grouped into
// connected components and clustered in 3D into object candidates.
//
// Input is any cloud with x y z (metres). An organized cloud with an
// `amplitude` field (a TOF camera) gets the amplitude region growing;
// without one (e.g. Kinect input) the labels come from geometry only:
// `outside` above near_height, `near` below it, never `shadow`.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"

namespace percept::tabletop {

// What a point is after segmentation.
enum class PointRole : uint8_t {
  kOther = 0,    // Invalid, off the table's prism, or in no object candidate.
  kTable = 1,    // In T (or an amplitude region merged into the table).
  kOutside = 2,  // In a region of an object outside the table's plane.
  kNear = 3,     // In a region of an object near the table's plane.
  kShadow = 4,   // In a small region of distinctive amplitude near the table.
};
const char* RoleName(PointRole role);  // "other", "table", "outside", "near", "shadow".

struct SegmentationOptions {
  // Organized clouds: pixels whose range lies between those of two opposite
  // neighbours by more than this (metres) on each side are flying pixels
  // (flying_pixels.h) and are dropped before anything else. 0 disables it.
  double flying_pixel_jump = 0.03;
  // RANSAC inlier distance of the table plane, metres.
  double plane_distance = 0.01;
  // When `up` is non-zero, only planes whose normal is within max_tilt_deg of
  // it are tables (PCL's perpendicular-plane model); zero: any plane.
  Eigen::Vector3f up = Eigen::Vector3f::Zero();
  double max_tilt_deg = 15;
  // At most this many planes are tried; the table is the one nearest the
  // viewpoint among those with at least min_plane_share of the largest's
  // inliers ("the largest planar model found closest the viewpoint").
  int max_planes = 3;
  double min_plane_share = 0.5;
  int min_table_points = 500;
  // RANSAC runs on at most this many points (a uniform stride), the inliers
  // are then counted on all.
  int ransac_points = 20000;
  // The prism above the table's convex hull: heights in metres along the
  // table normal (oriented towards the sensor). Points slightly below the
  // table are kept: glasses and bottles produce some (section V).
  double min_height = -0.03;
  double max_height = 0.5;
  // Object points below this height are `near`, above it `outside`.
  double near_height = 0.02;
  // Amplitude region growing: an amplitude region of at most this many
  // points that is not table is `shadow`.
  int shadow_max_points = 30;
  // A region of table-plane points joins the table when its normal is within
  // this angle of the table's.
  double merge_normal_deg = 10;
  // 3D clustering of object points (PCL Euclidean clusters), metres.
  double cluster_tolerance = 0.02;
  int min_cluster_points = 150;
  int max_cluster_points = 200000;
  // Parts of one occluded object: a candidate of which at least
  // merge_overlap of the points fall on a larger candidate's footprint on
  // the table (cells of footprint_cell metres, dilated by one cell) joins
  // it. > 1 disables merging.
  double merge_overlap = 0.5;
  double footprint_cell = 0.01;
  // Organized clouds: two candidates whose 3D gap is at most this (metres)
  // and whose image gap is covered by nearer points (an occluder) or at most
  // two pixels wide (a depth jump, e.g. a vessel's rim and its inside) are
  // one object. 0 disables it.
  double occlusion_max_gap = 0.15;
  // A candidate with fewer than fragment_share of the points of a larger one
  // within fragment_gap (metres) is a fragment of it (e.g. the inside of a
  // vessel seen over its rim) and joins it. 0 disables it.
  double fragment_share = 0.3;
  double fragment_gap = 0.07;
  // Components (connected points of one role in a cluster) smaller than this
  // are kept in the cluster but not listed as components.
  int min_component_points = 15;
  // Organized clouds with a `confidence` field: pixels whose confidence is
  // below low_confidence_share of the table's median, whose ray crosses the
  // table plane inside its hull, from max_height down to low_confidence_depth
  // (metres) below the plane, connected in the image, are object candidates
  // (low_confidence.h: glasses return little light, much of it displaced
  // below the table; metal gets low confidence). 0 disables it.
  double low_confidence_share = 0.5;
  double low_confidence_depth = 0.25;
  bool use_amplitude = true;  // False: geometry only even when amplitude is present.
  // Region growing on amplitude * range^2 (metres): without it the 1/r^2
  // fall-off across a table seen obliquely makes sigma of the table's
  // amplitude a large share of its mean (~45 % on the simulated views), so
  // the 2-sigma tests of section V separate nothing and flat objects with
  // their own amplitude (silverware) are merged into the table.
  bool range_compensated_amplitude = true;
  // Components (section V, Fig. 5 left) from the amplitude region growing
  // (TOF only; components.h): a candidate's points of one role, connected,
  // split into parts; parts of at least min_component_points are
  // components, the smaller parts' points join the component they touch.
  // amplitude_components: a part lies in one amplitude region.
  // component_smooth_deg > 0: a part is smooth, neighbouring points' normals
  // within this angle (degrees), so a box's faces, a plate's rim and bottom,
  // a mug's body and handle become components of their own and the
  // relations of VI-A describe the object's parts.
  // Defaults chosen on the validation scenes (seeds 200001-30, 40 training
  // scenes; full model overall / objects): role + 3D only 0.784 / 0.836;
  // amplitude regions 0.784 / 0.831 (a textured box's stripes become
  // components; with smooth parts too 0.784 / 0.846); smooth 25 deg with
  // max_relations 3 0.801 / 0.867 (20 deg 0.791 / 0.851 with max_relations
  // 2; 35 deg 0.777 / 0.836 with max_relations 2 and the ray height on). Both off
  // (and always without amplitude, e.g. Kinect): connected points of one
  // role (3D clusters).
  bool amplitude_components = false;
  double component_smooth_deg = 25;
  // A low-confidence region's height read from its pixels' rays
  // (low_confidence.h RayHeight) rather than its displaced points: the
  // features' `ray_height` (max_height stays the points'). On the
  // validation scenes with `appearance` in the model (full model overall /
  // objects): 0.822 / 0.877 either way, bottles 10 of 19 with it against 8
  // without, every Table I comparison further below the full model; on.
  // (Taken as max_height instead, it cost 4 candidates: 0.784 / 0.862.)
  // Cut at the object's axis and read at the 98th percentile (RayHeight's
  // header): 0.836 / 0.887.
  bool low_confidence_ray_height = true;

  absl::Status Validate() const;
};

// Table amplitude statistics of section V; `used` is false without amplitude.
struct AmplitudeStats {
  bool used = false;
  double mean = 0, sigma = 0;  // mu, sigma of the amplitude over T.
  double mean_difference = 0;  // mu-bar of equation (1).
};

struct Component {
  PointRole role = PointRole::kOther;
  std::vector<uint32_t> indices;  // Cloud indices.
};

struct ObjectCandidate {
  std::vector<uint32_t> indices;  // Cloud indices, sorted.
  std::vector<Component> components;
  // A low-confidence region's height read from its rays (low_confidence.h
  // RayHeight; with low_confidence_ray_height), metres; NaN otherwise. The
  // features' ray_height: the region's points are displaced.
  float ray_height = std::numeric_limits<float>::quiet_NaN();
  // Whether the candidate is a low-confidence region (low_confidence.h):
  // an object seen through its pass-through and displaced returns (glass)
  // rather than as a surface. The features' `appearance` (VI-A).
  bool low_confidence_region = false;
};

struct Segmentation {
  bool table_found = false;
  // Table plane n . p + d = 0, unit n towards the sensor: heights are n . p + d.
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  float d = 0;
  std::vector<uint32_t> table_indices;  // T, sorted.
  std::vector<Eigen::Vector3f> hull;    // Convex boundary of T (projected), in order.
  std::vector<PointRole> roles;         // One per cloud point.
  std::vector<ObjectCandidate> objects;
  AmplitudeStats amplitude;
  // One per cloud point with amplitude region growing: the point's region
  // id, -1 none; empty without it.
  std::vector<int32_t> amplitude_region;

  float Height(const Eigen::Vector3f& p) const { return normal.dot(p) + d; }
};

// Segments one view. A cloud without a table gives table_found = false and
// no objects (not an error); INVALID_ARGUMENT for a cloud without x y z or
// bad options; CANCELLED when `cancel` fires.
absl::StatusOr<Segmentation> Segment(const cloud::PointCloud& cloud,
                                     const SegmentationOptions& options,
                                     const CancelToken& cancel = {});

}  // namespace percept::tabletop
