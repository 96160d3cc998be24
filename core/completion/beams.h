// The beam spacing of a scan from one viewpoint, shared by the tests that
// look at a point's neighbouring beams (mixed_pixels.h, free_space.h).
#pragma once

#include <cstddef>
#include <vector>

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

namespace percept::completion {

// Median chord between a direction and its nearest other direction, over
// up to 1000 of the directions `slots` (indices into `directions`, unit
// vectors from the viewpoint; `tree` is built on them): the beam spacing,
// in radians (chords and angles agree at these sizes). 0 when no
// direction has a distinct neighbour.
double MedianBeamAngle(const pcl::KdTreeFLANN<pcl::PointXYZ>& tree,
                       const pcl::PointCloud<pcl::PointXYZ>& directions,
                       const std::vector<size_t>& slots);

}  // namespace percept::completion
