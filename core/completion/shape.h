// Oriented bounding boxes and the entity features of sub-class clustering
// (amn paper, section 3.1).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/cloud/point_cloud.h"

namespace percept::completion {

// An oriented box: world <- box frame `frame` (a rotation and the box
// centre), full edge lengths `size` along the frame's axes, the longest
// first (axes from the principal components of the points).
struct OrientedBox {
  Eigen::Isometry3f frame = Eigen::Isometry3f::Identity();
  Eigen::Vector3f size = Eigen::Vector3f::Zero();
};

// The box of `points` (at least one point); PCA axes sorted by extent,
// right-handed.
OrientedBox FitBox(const cloud::Points& points);

// The box of an entity whose third axis is the normal of the entity's
// dominant plane (PCL's RANSAC plane fit, inliers within
// `plane_distance` metres) and whose first two axes are those of the
// least-area rectangle around the points projected onto that plane, the
// longer first; `size`
// holds the two in-plane edges and then the extent along the normal.
// Why: a window's points lie on its frame and on what is seen through the
// glass, up to the niche's depth behind it; how deep the laser sees
// depends on the view angle, so the depth is often as long as the
// window's width and the principal axes of FitBox swap between entities
// of one kind. The dominant plane (the curtain or the frame, parallel to
// the facade) fixes the frame. Falls back to FitBox for fewer than 10
// points or when no plane holds a third of them.
OrientedBox FitPlaneBox(const cloud::Points& points, double plane_distance);

// FitPlaneBox's box on a given plane: third axis `plane_normal` (unit),
// the first two those of the least-area rectangle around the points
// projected onto the plane. FitBox for no points or a zero normal.
OrientedBox FitBoxOnPlane(const cloud::Points& points, const Eigen::Vector3f& plane_normal);

// The unit normals of up to `count` planes of `points`, largest first:
// RANSAC planes (inliers within `plane_distance` metres) found one after
// another on the points the planes before left over, each holding at
// least `min_share` of all the points. Empty for fewer than 10 points.
// Why: the largest plane of an entity is not always the one its box should
// lie in (a window seen from the side shows a reveal as large as the part
// of the back it shows), so Complete picks, among each entity's planes,
// the orientation its class agrees on.
std::vector<Eigen::Vector3f> PlaneNormals(const cloud::Points& points, double plane_distance,
                                          int count = 3, double min_share = 0.15);

// The three entity features of section 3.1 on the box `box` of
// FitPlaneBox, made scale-free so that one clustering threshold works for
// windows and buildings alike:
//   [0] ln(area of B's face in the dominant plane) / 2 (the log of the
//       face's mean edge; each edge at least 1 cm). The paper uses the
//       volume of B; its depth edge is how far the sensor saw into the
//       entity (through a window's glass), which varies with the view
//       angle by a factor of two between windows of one kind, so it is
//       left out;
//   [1] second-longest / longest in-plane edge of B, in [0, 1];
//   [2] ln(radius), radius = the largest distance of a point to the
//       centroid of P, both projected onto the dominant plane (for the
//       same reason), at least 1 cm.
// A distance of t between two entities' features means their sizes differ
// by a factor of about e^t (t = 0.25: 28 %) or their edge ratios by t.
std::array<double, 3> EntityFeatures(const cloud::Points& points, const OrientedBox& box);

}  // namespace percept::completion
