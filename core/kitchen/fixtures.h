// Fixture segmentation on furniture faces (kitchen CRF paper, section V-A):
// the face's rectangle (its extents along the two in-plane directions), the
// points on that rectangle in front of the face that belong to no plane,
// grouped into Euclidean clusters (PCL); each cluster is tried as a 3D line
// (a handle bar) and as a 3D circle (a knob seen from the front) by RMSAC,
// refined (PCL's model optimization: least squares for lines,
// Levenberg-Marquardt for circles), and the candidate with the smaller mean
// Euclidean error among those with plausible sizes is kept.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "core/cloud/point_cloud.h"
#include "core/kitchen/features.h"
#include "core/kitchen/planes.h"
#include "core/kitchen/regions.h"

namespace percept::kitchen {

struct FixtureOptions {
  double min_offset = 0.012;  // In front of the face, metres.
  double max_offset = 0.08;
  double margin = 0.01;              // Points this far outside the rectangle still count, metres,
  double edge_inset = 0.02;          // but a fixture's centre lies this far inside it.
  double cluster_tolerance = 0.015;  // Euclidean clusters, metres.
  int min_points = 12;               // A fixture has at least this many points,
  int max_points = 5000;             // and at most this many.
  double line_distance = 0.012;  // RMSAC inlier distances, metres (handle bar: its radius + noise).
  double circle_distance = 0.005;
  double min_handle_length = 0.06;  // Metres.
  double max_handle_length = 0.7;
  double max_handle_span = 0.9;  // A bar spans at most this share of its face along it.
  double min_knob_radius = 0.008;
  double max_knob_radius = 0.04;
  double min_inlier_share = 0.6;
  // RMSAC's T(d,d) pretest: d random points must all be inliers before a
  // model is scored. 1 = the T(1,1) test the planes use; 0 = PCL's default
  // (10 % of the points), under which a bar or outline whose points spread
  // about the model by its radius plus noise almost never passed.
  int pretest_points = 1;
  absl::Status Validate() const;
};

struct DetectedFixture {
  enum class Kind { kHandle, kKnob };
  Kind kind = Kind::kHandle;
  int region = -1;                                     // Index of the face's region.
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // Bar midpoint or knob centre.
  Eigen::Vector3f axis = Eigen::Vector3f::UnitZ();     // Bar direction or knob normal.
  float size = 0;                                      // Bar length or knob diameter.
  double error = 0;                                    // Mean distance to the model, metres.
  std::vector<uint32_t> points;                        // Cloud indices of the cluster.
};

// The face rectangle of section V-A: four oriented lines of most consensus
// (lines along v for the left and right edges, along u for the bottom and
// top; the direction is given, so the best line is found exhaustively, see
// fixtures.cc), each to the edge evidence of its side -
// the points seen through the gap just behind the face beyond the region's
// side (stopper_min..stopper_depth behind the plane, within `band` metres
// outside it: the gap between coplanar fronts, where the region growing's
// stoppers cut the region short of the real edge), or else the region's own
// boundary points on that side (an exposed edge). `geometry` with u_min,
// u_max, v_min, v_max moved onto the four lines; a side without evidence or
// fit keeps its robust extent.
struct RectangleOptions {
  double stopper_min = 0.012;  // Gap evidence behind the face, metres (RegionOptions').
  double stopper_depth = 0.05;
  double band = 0.06;            // Beyond the region's side, metres.
  double line_distance = 0.006;  // Inlier distance, metres.
  int min_points = 6;            // Evidence needed on a side.
  // The region's own boundary points count for a side only within this
  // share of the face's width / height from that side: the outline of a
  // hole in the face's middle (the shadow a handle bar casts on a wall
  // cupboard seen from below) moved a bottom edge 0.2 m up, above the
  // handle; a joint to a neighbour's piece merged into the region (< 1/4
  // of it, seeds 14, 18, 19) still counts.
  double own_share = 0.25;
};
RegionGeometry FaceRectangle(const cloud::Points& points, const std::vector<uint32_t>& off_plane,
                             const Region& face, const RegionGeometry& geometry,
                             const RectangleOptions& options = {});

// The points no plane took (plane_of_point < 0), for FindFixtures.
std::vector<uint32_t> OffPlanePoints(const cloud::Points& points, const PlaneDecomposition& planes);

// Fixtures on one face. `off_plane`: OffPlanePoints.
std::vector<DetectedFixture> FindFixtures(const cloud::Points& points,
                                          const std::vector<uint32_t>& off_plane,
                                          const Region& face, const RegionGeometry& geometry,
                                          int region_index, const FixtureOptions& options);

// FurnitureFeatures' view of a face's fixtures: counts, the in-plane
// distance from the rectangle's centre to the nearest (no_fixture_distance
// without any), horizontal bars (closer to g.u than to g.v) and the longest
// bar.
FixtureSummary SummarizeFixtures(const RegionGeometry& g, const Eigen::Vector3f& normal,
                                 const std::vector<DetectedFixture>& fixtures,
                                 double no_fixture_distance);

}  // namespace percept::kitchen
