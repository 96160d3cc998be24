// Triangle meshes for the virtual sensors' scenes (core/sim): the primitive
// shapes that scenes are built from. Every primitive is made in its own
// frame, in metres, and placed in the world by the pose it is added to the
// scene with (scene.h). Triangle winding is not significant: the sensors
// use unsigned incidence angles.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace percept::sim {

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;  // Vertex indices.

  // Appends `other` (its vertices placed by `pose`).
  void Append(const Mesh& other, const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity());
  Mesh Transformed(const Eigen::Isometry3d& pose) const;
  // Vertices scaled per axis (ellipsoids from spheres).
  Mesh Scaled(const Eigen::Vector3d& factors) const;
  Eigen::AlignedBox3d Bounds() const;  // Empty box for an empty mesh.
  // Total surface area, m^2.
  double Area() const;
};

// An axis-aligned box of edge lengths `size`, centred at the origin.
Mesh MakeBox(const Eigen::Vector3d& size);

// A rectangle of size.x() by size.y() in the plane z = 0, centred at the
// origin (two triangles).
Mesh MakePlane(const Eigen::Vector2d& size);

// A surface of revolution about the z axis: `profile` lists (radius, z)
// points in order, swept through 360 degrees in `segments` steps. A profile
// point of radius 0 closes the surface at the axis; `closed` joins the last
// profile point back to the first (a torus). Radii must be >= 0.
Mesh MakeLathe(const std::vector<Eigen::Vector2d>& profile, int segments, bool closed = false);

// A closed cylinder of `radius` from z = 0 to z = height.
Mesh MakeCylinder(double radius, double height, int segments = 24);

// A closed cone frustum from radius `bottom` at z = 0 to radius `top` at
// z = height (top = 0 gives a cone).
Mesh MakeCone(double bottom, double top, double height, int segments = 24);

// A sphere of `radius` centred at the origin.
Mesh MakeSphere(double radius, int segments = 24);

// A torus about the z axis: ring radius `major`, tube radius `minor`.
Mesh MakeTorus(double major, double minor, int segments = 24, int tube_segments = 12);

// An open-topped vessel (mug, glass, bowl) standing on z = 0: outer radius
// `radius`, height `height`, wall and bottom thickness `wall`.
Mesh MakeCup(double radius, double height, double wall, int segments = 24);

}  // namespace percept::sim
