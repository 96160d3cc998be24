#include "core/sim/scene.h"

#include <cmath>
#include <cstdint>
#include <random>

namespace percept::sim {
namespace {

// A hash of an integer lattice point to [0, 1), for the noise texture.
float LatticeNoise(int x, int y, int z) {
  uint64_t h = static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
               static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
               static_cast<uint64_t>(z) * 0x165667B19E3779F9ull;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<float>(h & 0xFFFFFF) / 16777216.0f;
}

}  // namespace

Eigen::Vector3f Material::ColorAt(const Eigen::Vector3f& p) const {
  const double s = texture.scale > 0 ? texture.scale : 1.0;
  const auto cell = [&](int k) { return static_cast<int>(std::floor(p[k] / s)); };
  float t = 0;
  switch (texture.kind) {
    case Texture::Kind::kNone:
      return color;
    case Texture::Kind::kChecker:
      t = ((cell(0) + cell(1) + cell(2)) & 1) ? 1.0f : 0.0f;
      break;
    case Texture::Kind::kStripes:
      t = (cell(0) + cell(1)) & 1 ? 1.0f : 0.0f;
      break;
    case Texture::Kind::kGrid: {
      const auto line = [&](int k) {
        const double f = p[k] / s - std::floor(p[k] / s);
        return f < 0.08 || f > 0.92;
      };
      t = line(0) || line(1) ? 1.0f : 0.0f;
      break;
    }
    case Texture::Kind::kNoise:
      t = LatticeNoise(cell(0), cell(1), cell(2));
      break;
  }
  return (1 - t) * color + t * texture.color2;
}

bool Object::Contains(const Eigen::Vector3d& p, double margin) const {
  const Eigen::Vector3d local = pose.inverse() * p - box_center;
  return (local.cwiseAbs().array() <= (box_size / 2).array() + margin).all();
}

uint32_t Scene::AddMesh(const Mesh& mesh, const Eigen::Isometry3d& pose, const Surface& surface) {
  meshes_.push_back({mesh.Transformed(pose), surface});
  kinds_.emplace_back(false, static_cast<uint32_t>(meshes_.size() - 1));
  return static_cast<uint32_t>(kinds_.size() - 1);
}

uint32_t Scene::AddPoints(const std::vector<Eigen::Vector3f>& points, float radius,
                          const Eigen::Isometry3d& pose, const Surface& surface) {
  PointGeometry g{{}, radius, surface};
  const Eigen::Isometry3f f = pose.cast<float>();
  for (const Eigen::Vector3f& p : points) {
    if (p.allFinite()) g.points.push_back(f * p);
  }
  point_models_.push_back(std::move(g));
  kinds_.emplace_back(true, static_cast<uint32_t>(point_models_.size() - 1));
  return static_cast<uint32_t>(kinds_.size() - 1);
}

int32_t Scene::AddObject(Object object) {
  if (object.instance == 0) object.instance = NewInstance();
  objects.push_back(std::move(object));
  return objects.back().instance;
}

const Surface& Scene::surface(uint32_t geometry) const {
  const auto [points, index] = kinds_[geometry];
  return points ? point_models_[index].surface : meshes_[index].surface;
}

const Object* Scene::FindObject(int32_t instance) const {
  for (const Object& o : objects) {
    if (o.instance == instance) return &o;
  }
  return nullptr;
}

Eigen::AlignedBox3d Scene::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const MeshGeometry& g : meshes_) box.extend(g.mesh.Bounds());
  for (const PointGeometry& g : point_models_) {
    for (const Eigen::Vector3f& p : g.points) box.extend(p.cast<double>());
  }
  return box;
}

std::vector<Eigen::Vector3f> SampleObjectSurface(const Scene& scene, int32_t instance,
                                                 double spacing, uint64_t seed) {
  std::vector<Eigen::Vector3f> out;
  const Object* object = scene.FindObject(instance);
  if (!object || !(spacing > 0)) return out;
  const Eigen::Isometry3d object_from_world = object->pose.inverse();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  const double density = 1 / (spacing * spacing);
  for (const Scene::MeshGeometry& m : scene.meshes()) {
    if (m.surface.instance != instance) continue;
    for (const Eigen::Vector3i& t : m.mesh.triangles) {
      const Eigen::Vector3d a = m.mesh.vertices[t[0]].cast<double>(),
                            b = m.mesh.vertices[t[1]].cast<double>(),
                            c = m.mesh.vertices[t[2]].cast<double>();
      // Expected count area * density, the fraction drawn as one more point.
      const double expected = 0.5 * (b - a).cross(c - a).norm() * density;
      const int count = static_cast<int>(expected) + (unit(rng) < expected - std::floor(expected));
      for (int i = 0; i < count; ++i) {
        const double r = std::sqrt(unit(rng)), s = unit(rng);  // Uniform on the triangle.
        const Eigen::Vector3d p = (1 - r) * a + r * (1 - s) * b + r * s * c;
        out.push_back((object_from_world * p).cast<float>());
      }
    }
  }
  for (const Scene::PointGeometry& g : scene.point_models())
    if (g.surface.instance == instance)
      for (const Eigen::Vector3f& p : g.points)
        out.push_back((object_from_world * p.cast<double>()).cast<float>());
  return out;
}

}  // namespace percept::sim
