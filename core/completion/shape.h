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

// The three entity features of section 3.1, made scale-free so that one
// clustering threshold works for windows and buildings alike:
//   [0] ln(volume of B) / 3, with each edge at least 1 cm (a planar
//       entity still has a volume): the log of the box's mean edge;
//   [1] second-longest / longest edge of B, in [0, 1];
//   [2] ln(radius), radius = the largest distance of a point to the
//       centroid of P, at least 1 cm.
// A distance of t between two entities' features means their sizes differ
// by a factor of about e^t (t = 0.15: 16 %) or their edge ratios by t.
std::array<double, 3> EntityFeatures(const cloud::Points& points, const OrientedBox& box);

}  // namespace percept::completion
