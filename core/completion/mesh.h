// Mesh generation (amn paper, section 3.3): the points are inserted into a
// grid over their oriented bounding box that stores, per cell c, the
// expected number of points in c when each point's position is modelled
// by an isotropic Gaussian centred on c,
//   E(c) = sum_p exp(-|p - centre(c)|^2 / (2 sigma^2)),
// and marching cubes (VTK's vtkFlyingEdges3D) extracts the contour that
// separates occupied from free cells: the iso level is iso_fraction times
// the median of E over the cells that hold a point, so it follows the
// cloud's sampling density. On a thin surface the contour is a closed
// shell at about sigma * sqrt(2 ln(1 / iso_fraction)) either side of it
// (0.5: 1.18 sigma; with the defaults, 1.4 cm). sigma should be at least
// half the point spacing, or the shell breaks into blobs.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::completion {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;

  TriangleMesh Transformed(const Eigen::Isometry3f& pose) const;
  double Area() const;
  // About `per_square_metre` points spread uniformly over the triangles
  // (deterministic for a seed), for distances between surfaces.
  cloud::Points Sample(double per_square_metre, uint64_t seed = 1) const;
};

struct MeshOptions {
  // Grid cell edge and Gaussian sigma, metres. A prototype merges many
  // entities, so it is several times denser than one scan (5 cm spacing in
  // the facade scans, about 1-2 cm merged): 1.2 cm keeps the shell within
  // 1.4 cm of the surface and gave completeness 0.53 / accuracy 0.43 on the
  // development facades against 0.45 / 0.39 for 2 cm cells and sigma
  // (docs/benchmarks/completion.sh).
  double cell = 0.01;
  double sigma = 0.012;
  double iso_fraction = 0.5;  // In (0, 1).
  // Larger grids get coarser cells (x 1.25 until they fit): a 50 x 11 m
  // wall gets cells of about 3.5 cm, a window keeps `cell`.
  int64_t max_cells = 1 << 23;
};

// The mesh of `points` (at least one finite point); an empty mesh when
// the contour is empty.
absl::StatusOr<TriangleMesh> MeshPoints(const cloud::Points& points, const MeshOptions& options);

}  // namespace percept::completion
