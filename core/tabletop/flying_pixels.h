// Flying pixels of an organized range image. A time-of-flight camera blends
// the ranges of foreground and background where a pixel straddles an
// occluding edge ("very noisy at occluding edges", bln paper, section III):
// the blended points float between the object and what is behind it, and in
// 3D they join touching objects and the table into one cluster.
//
// A pixel is flying when, along one of the four lines through it (row,
// column, both diagonals), one neighbour is nearer and the opposite one is
// farther, each by more than `jump` metres of range from the sensor origin.
// A real object edge has a near neighbour on its surface side and is kept;
// a chain of blended pixels has a nearer and a farther neighbour everywhere.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/cloud/point_cloud.h"

namespace percept::tabletop {

// One flag per pixel (row-major, width x height = points.size()); pixels
// with a non-finite point or neighbour pair are never flagged. O(pixels).
std::vector<char> FlyingPixels(const cloud::Points& points, uint32_t width, uint32_t height,
                               const Eigen::Vector3f& origin, double jump);

}  // namespace percept::tabletop
