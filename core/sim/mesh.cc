#include "core/sim/mesh.h"

#include <cmath>
#include <numbers>

namespace percept::sim {

void Mesh::Append(const Mesh& other, const Eigen::Isometry3d& pose) {
  const int offset = static_cast<int>(vertices.size());
  const Eigen::Isometry3f f = pose.cast<float>();
  for (const Eigen::Vector3f& v : other.vertices) vertices.push_back(f * v);
  for (const Eigen::Vector3i& t : other.triangles) {
    triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  }
}

Mesh Mesh::Transformed(const Eigen::Isometry3d& pose) const {
  Mesh out;
  out.Append(*this, pose);
  return out;
}

Mesh Mesh::Scaled(const Eigen::Vector3d& factors) const {
  Mesh out = *this;
  for (Eigen::Vector3f& v : out.vertices) v = v.cwiseProduct(factors.cast<float>());
  return out;
}

Eigen::AlignedBox3d Mesh::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3f& v : vertices) box.extend(v.cast<double>());
  return box;
}

double Mesh::Area() const {
  double area = 0;
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector3f a = vertices[t[0]], b = vertices[t[1]], c = vertices[t[2]];
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

Mesh MakeBox(const Eigen::Vector3d& size) {
  Mesh m;
  const Eigen::Vector3f h = (size / 2).cast<float>();
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(), i & 4 ? h.z() : -h.z());
  }
  // Two triangles per face, corners as bit patterns (x = 1, y = 2, z = 4).
  static const int kFaces[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                                   {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  for (const auto& f : kFaces) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

Mesh MakePlane(const Eigen::Vector2d& size) {
  Mesh m;
  const float hx = static_cast<float>(size.x() / 2), hy = static_cast<float>(size.y() / 2);
  m.vertices = {{-hx, -hy, 0}, {hx, -hy, 0}, {hx, hy, 0}, {-hx, hy, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

Mesh MakeLathe(const std::vector<Eigen::Vector2d>& profile, int segments, bool closed) {
  Mesh m;
  const int n = static_cast<int>(profile.size());
  for (int s = 0; s < segments; ++s) {
    const double a = 2 * std::numbers::pi * s / segments;
    for (const Eigen::Vector2d& p : profile) {
      m.vertices.emplace_back(static_cast<float>(p.x() * std::cos(a)),
                              static_cast<float>(p.x() * std::sin(a)), static_cast<float>(p.y()));
    }
  }
  const int rings = closed ? n : n - 1;
  for (int s = 0; s < segments; ++s) {
    const int s1 = (s + 1) % segments;
    for (int i = 0; i < rings; ++i) {
      const int i1 = (i + 1) % n;
      const int a = s * n + i, b = s1 * n + i, c = s1 * n + i1, d = s * n + i1;
      if (profile[i].x() > 0) m.triangles.emplace_back(a, b, c);
      if (profile[i1].x() > 0) m.triangles.emplace_back(a, c, d);
    }
  }
  return m;
}

Mesh MakeCylinder(double radius, double height, int segments) {
  return MakeCone(radius, radius, height, segments);
}

Mesh MakeCone(double bottom, double top, double height, int segments) {
  std::vector<Eigen::Vector2d> profile = {{0, 0}, {bottom, 0}, {top, height}};
  if (top > 0) profile.emplace_back(0, height);
  return MakeLathe(profile, segments);
}

Mesh MakeSphere(double radius, int segments) {
  std::vector<Eigen::Vector2d> profile;
  const int rings = std::max(segments / 2, 2);
  for (int i = 0; i <= rings; ++i) {
    const double a = -std::numbers::pi / 2 + std::numbers::pi * i / rings;
    profile.emplace_back(i == 0 || i == rings ? 0.0 : radius * std::cos(a), radius * std::sin(a));
  }
  return MakeLathe(profile, segments);
}

Mesh MakeTorus(double major, double minor, int segments, int tube_segments) {
  std::vector<Eigen::Vector2d> profile;
  for (int i = 0; i < tube_segments; ++i) {
    const double a = 2 * std::numbers::pi * i / tube_segments;
    profile.emplace_back(major + minor * std::cos(a), minor * std::sin(a));
  }
  return MakeLathe(profile, segments, /*closed=*/true);
}

Mesh MakeCup(double radius, double height, double wall, int segments) {
  const double inner = std::max(radius - wall, 0.0);
  return MakeLathe(
      {{0, 0}, {radius, 0}, {radius, height}, {inner, height}, {inner, wall}, {0, wall}}, segments);
}

}  // namespace percept::sim
