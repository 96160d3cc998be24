// Over-segmentation of an RGB-D frame (rgbd-mrf paper, section III-A):
// SLIC adapted to depth (slic.h) on the channels [L, a, b, (m / S) * z *
// depth_scale] with the pixel term (m / S)^2 (dx^2 + dy^2): the distance is
// then exactly equation (1), D^2 = d_c^2 + (m / S)^2 d_s^2 with d_s over
// (x, y, z) (z in depth_scale units per metre; the default 100 counts 1 cm
// of depth like one pixel), searched in the paper's 2S x 2S window. The
// improvements of section V: `metric`, the spatial channels are the 3D
// point in metres scaled by m / metric_size and the pixel term is off, so
// regions are compact in metres rather than pixels; `search_3d`, each pixel
// is contested by the clusters whose 3D centre is within search_radius
// metres instead of those of the image window ("search in the full 3D
// neighbourhood"). `opencv` runs OpenCV contrib's SuperpixelSLIC on the
// same channels instead (the reference, ~8x slower; image window only).
//
// Then the region adjacency graph (two regions are neighbours when they
// share a boundary pixel, 4-connectivity) and per-region statistics.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/rgbd/frame.h"

namespace percept::rgbd {

struct SlicOptions {
  int region_size = 15;      // S, pixels (the paper's 15).
  double compactness = 10;   // m (the paper's 10).
  double depth_scale = 100;  // z units per metre in equation (1).
  int iterations = 10;
  int min_element_percent = 25;  // Connectivity: smaller pieces join a neighbour (% of S^2).
  bool metric = false;           // Section V: 3D distances in metres.
  double metric_size = 0.06;     // Metres, the spatial scale when `metric`.
  bool search_3d = false;        // Section V: 3D search neighbourhood.
  double search_radius = 0.08;   // Metres, when search_3d.
  bool opencv = false;           // OpenCV contrib's SuperpixelSLIC (reference).
  absl::Status Validate() const;
};

struct Region {
  int pixels = 0;
  Eigen::Vector2f centroid = Eigen::Vector2f::Zero();  // Mean (u, v), pixels.
  Eigen::Vector2i centre = Eigen::Vector2i::Zero();    // Morphological centre (u, v).
  Eigen::Vector3f lab = Eigen::Vector3f::Zero();       // Mean L (0..100), a, b.
  Eigen::Vector3f point = Eigen::Vector3f::Zero();     // Mean 3D point, optical frame.
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();    // Unit, towards the camera (PCA).
  float depth = 0;                                     // Mean z, metres.
};

struct Superpixels {
  cv::Mat labels;  // CV_32SC1, region index per pixel, 0..count-1.
  int count = 0;
  std::vector<Region> regions;
  std::vector<std::pair<int, int>> edges;  // i < j, sorted, unique.
};

// Runs on a hole-filled frame (every pixel has a point, hole_filling.h).
// INVALID_ARGUMENT for bad options, mismatched sizes or missing points.
absl::StatusOr<Superpixels> Oversegment(const Frame& filled, const SlicOptions& options);

// Adjacency of a label image (shared 4-connected boundary), i < j, sorted.
std::vector<std::pair<int, int>> RegionAdjacency(const cv::Mat& labels);

// Pairs (i < j) of regions whose mean points are within `radius` metres
// (section V's 3D neighbourhood), sorted.
std::vector<std::pair<int, int>> RegionNeighbours3d(const std::vector<Region>& regions,
                                                    double radius);

}  // namespace percept::rgbd
