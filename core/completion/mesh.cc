#include "core/completion/mesh.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "core/completion/shape.h"

namespace percept::completion {
namespace {

struct Grid {
  Eigen::Vector3f origin;  // Box frame coordinates of cell (0, 0, 0)'s centre.
  Eigen::Vector3i dims;
  float cell;
  std::vector<float> values;

  int64_t Index(int x, int y, int z) const {
    return (static_cast<int64_t>(z) * dims.y() + y) * dims.x() + x;
  }
};

Grid Splat(const cloud::Points& local, const Eigen::Vector3f& low, const Eigen::Vector3f& high,
           const MeshOptions& options) {
  const float reach = static_cast<float>(3 * options.sigma);
  Grid grid;
  grid.cell = static_cast<float>(options.cell);
  // The margin is one cell either side, so it grows with the cell.
  const auto extent_for = [&](float cell) {
    return Eigen::Vector3f(high - low + Eigen::Vector3f::Constant(2 * reach + 2 * cell));
  };
  while ((extent_for(grid.cell) / grid.cell).prod() > static_cast<float>(options.max_cells))
    grid.cell *= 1.25f;
  const Eigen::Vector3f extent = extent_for(grid.cell);
  grid.dims = (extent / grid.cell).array().ceil().cast<int>().max(2);
  grid.origin = low - Eigen::Vector3f::Constant(reach + grid.cell);
  grid.values.assign(static_cast<size_t>(grid.dims.prod()), 0.0f);
  const float inv = static_cast<float>(1 / (2 * options.sigma * options.sigma));
  const int span = static_cast<int>(std::ceil(reach / grid.cell));
  for (const auto& p : local) {
    const Eigen::Vector3i c = ((p - grid.origin) / grid.cell).array().round().cast<int>();
    for (int z = std::max(0, c.z() - span); z <= std::min(grid.dims.z() - 1, c.z() + span); ++z) {
      for (int y = std::max(0, c.y() - span); y <= std::min(grid.dims.y() - 1, c.y() + span); ++y) {
        for (int x = std::max(0, c.x() - span); x <= std::min(grid.dims.x() - 1, c.x() + span);
             ++x) {
          const Eigen::Vector3f centre = grid.origin + grid.cell * Eigen::Vector3f(x, y, z);
          grid.values[grid.Index(x, y, z)] += std::exp(-(p - centre).squaredNorm() * inv);
        }
      }
    }
  }
  return grid;
}

float IsoLevel(const Grid& grid, const cloud::Points& local, double fraction) {
  std::vector<float> at_points;
  at_points.reserve(local.size());
  for (const auto& p : local) {
    const Eigen::Vector3i c = ((p - grid.origin) / grid.cell)
                                  .array()
                                  .round()
                                  .cast<int>()
                                  .max(0)
                                  .min(grid.dims.array() - 1);
    at_points.push_back(grid.values[grid.Index(c.x(), c.y(), c.z())]);
  }
  std::nth_element(at_points.begin(), at_points.begin() + at_points.size() / 2, at_points.end());
  return static_cast<float>(fraction) * at_points[at_points.size() / 2];
}

TriangleMesh Contour(const Grid& grid, float iso, const Eigen::Isometry3f& to_world) {
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(grid.dims.x(), grid.dims.y(), grid.dims.z());
  image->SetOrigin(grid.origin.x(), grid.origin.y(), grid.origin.z());
  image->SetSpacing(grid.cell, grid.cell, grid.cell);
  // VTK reads the grid's values in place (save = 1: it does not free them).
  auto scalars = vtkSmartPointer<vtkFloatArray>::New();
  scalars->SetArray(const_cast<float*>(grid.values.data()),
                    static_cast<vtkIdType>(grid.values.size()), 1);
  image->GetPointData()->SetScalars(scalars);
  auto contour = vtkSmartPointer<vtkFlyingEdges3D>::New();
  contour->SetInputData(image);
  contour->SetValue(0, iso);
  contour->ComputeNormalsOff();
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  vtkPolyData* poly = contour->GetOutput();
  TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<size_t>(poly->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < poly->GetNumberOfPoints(); ++i) {
    double p[3];
    poly->GetPoint(i, p);
    mesh.vertices.push_back(to_world * Eigen::Vector3f(p[0], p[1], p[2]));
  }
  vtkCellArray* polys = poly->GetPolys();
  const vtkIdType* ids = nullptr;
  vtkIdType count = 0;
  for (polys->InitTraversal(); polys->GetNextCell(count, ids);) {
    if (count == 3) {
      mesh.triangles.push_back({static_cast<uint32_t>(ids[0]), static_cast<uint32_t>(ids[1]),
                                static_cast<uint32_t>(ids[2])});
    }
  }
  return mesh;
}

}  // namespace

TriangleMesh TriangleMesh::Transformed(const Eigen::Isometry3f& pose) const {
  TriangleMesh out = *this;
  for (auto& v : out.vertices) v = pose * v;
  return out;
}

double TriangleMesh::Area() const {
  double area = 0;
  for (const auto& t : triangles) {
    area += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  }
  return area;
}

cloud::Points TriangleMesh::Sample(double per_square_metre, uint64_t seed) const {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<float> unit(0, 1);
  cloud::Points out;
  double carry = 0;
  for (const auto& t : triangles) {
    const Eigen::Vector3f a = vertices[t[0]], b = vertices[t[1]], c = vertices[t[2]];
    carry += 0.5 * (b - a).cross(c - a).norm() * per_square_metre;
    for (; carry >= 1; carry -= 1) {
      float u = unit(random), v = unit(random);
      if (u + v > 1) u = 1 - u, v = 1 - v;
      out.push_back(a + u * (b - a) + v * (c - a));
    }
  }
  return out;
}

absl::StatusOr<TriangleMesh> MeshPoints(const cloud::Points& points, const MeshOptions& options) {
  if (!(options.cell > 0) || !(options.sigma > 0) || !(options.iso_fraction > 0) ||
      !(options.iso_fraction < 1) || options.max_cells < 8) {
    return absl::InvalidArgumentError(
        "mesh options: cell and sigma must be > 0, iso_fraction in (0, 1), max_cells >= 8");
  }
  cloud::Points finite;
  for (const auto& p : points) {
    if (p.allFinite()) finite.push_back(p);
  }
  if (finite.empty()) return absl::InvalidArgumentError("mesh: no finite point");
  const OrientedBox box = FitBox(finite);
  cloud::Points local;
  local.reserve(finite.size());
  const Eigen::Isometry3f to_local = box.frame.inverse();
  Eigen::Vector3f low = Eigen::Vector3f::Constant(INFINITY), high = -low;
  for (const auto& p : finite) {
    local.push_back(to_local * p);
    low = low.cwiseMin(local.back());
    high = high.cwiseMax(local.back());
  }
  const Grid grid = Splat(local, low, high, options);
  return Contour(grid, IsoLevel(grid, local, options.iso_fraction), box.frame);
}

}  // namespace percept::completion
