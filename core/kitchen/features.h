// Region geometry and the level-1 / level-2 features of the kitchen CRF
// paper (Tables I-III). Lengths in metres, Z up.
//
//   horizontal (Table I):  H_h height of the plane, L_h and W_h extents
//                          along the first and second principal components
//   vertical (Table II):   H_v = M_z - m_z, D_v^f = m_z - floor z,
//                          D_v^c = ceiling z - M_z, W_v extent along the
//                          horizontal direction of the face
//   furniture (Table III): H_f, W_f height and width of the face, N_h, N_k
//                          handles and knobs on it, D_m distance from the
//                          face centre to the closest fixture (no_fixture_distance
//                          when there is none)
//
// Extents are robust: between the extent_quantile and 1 - extent_quantile
// quantiles of the region's points.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/cloud/point_cloud.h"
#include "core/kitchen/regions.h"

namespace percept::kitchen {

struct RegionGeometry {
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  // In-plane axes: vertical regions u horizontal (the viewer's right when
  // facing the normal), v up; horizontal regions the principal components.
  Eigen::Vector3f u = Eigen::Vector3f::UnitX(), v = Eigen::Vector3f::UnitY();
  float u_min = 0, u_max = 0, v_min = 0, v_max = 0;  // Robust, coordinates along u / v.
  float z_min = 0, z_max = 0;                        // Robust.
  Eigen::AlignedBox3f box;                           // All points.
  float Width() const { return u_max - u_min; }
  float Height() const { return v_max - v_min; }
  // The point on the plane at in-plane coordinates (a, b).
  Eigen::Vector3f At(float a, float b) const;
};

RegionGeometry Describe(const cloud::Points& points, const Region& region,
                        double extent_quantile = 0.01);

constexpr int kHorizontalFeatures = 3;
constexpr int kVerticalFeatures = 4;
constexpr int kFurnitureFeatures = 8;

std::vector<double> HorizontalFeatures(const RegionGeometry& g);
std::vector<double> VerticalFeatures(const RegionGeometry& g, double floor_z, double ceiling_z);
// What FurnitureFeatures needs of a face's fixtures.
struct FixtureSummary {
  int handles = 0, knobs = 0;
  double min_distance = 0;     // Face centre to the nearest fixture, in the plane, metres.
  int horizontal_handles = 0;  // Bars within 45 degrees of the face's horizontal axis.
  double longest_handle = 0;   // Metres; 0 without handles.
};

// Table III - height H_f, width W_f, N_h, N_k, D_m - plus three of ours
// (the paper's level-2 features cannot tell appliances from cupboards, its
// section VII): the number of horizontal handles and the longest handle's
// length (an oven's or dishwasher's long horizontal bar against a door's
// short vertical one or a drawer's short horizontal one), and `facing`,
// |cos| of the angle between the face's normal and the dominant normal of
// the furniture faces (DominantNormal): carcass sides stand across the
// fronts.
std::vector<double> FurnitureFeatures(const RegionGeometry& g, const FixtureSummary& fixtures,
                                      double facing);

// Pairs (i < j) of `items` whose boxes are at most `gap` metres apart.
std::vector<std::pair<int, int>> NeighbourPairs(const std::vector<const RegionGeometry*>& items,
                                                double gap);

}  // namespace percept::kitchen
