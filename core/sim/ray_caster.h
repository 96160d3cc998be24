// RayCaster: nearest-hit ray casting against a Scene (scene.h) on Embree 3.
// The Embree BVH is built once, in the constructor, over every mesh and
// point model of the scene; casting is thread-safe and const. Geometry ids
// in hits are the scene's (Scene::surface(id) gives material and labels).
// Embree stays behind this header.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/sim/scene.h"

namespace percept::sim {

constexpr float kInfinity = std::numeric_limits<float>::infinity();
constexpr uint32_t kMiss = std::numeric_limits<uint32_t>::max();

struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f direction = Eigen::Vector3f::UnitX();  // Unit length.
  float tnear = 0;                                       // Metres along direction.
  float tfar = kInfinity;
};

struct Hit {
  float t = kInfinity;                               // Range along the unit direction, metres.
  uint32_t geometry = kMiss;                         // Scene geometry id; kMiss when nothing hit.
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // Unit geometric normal, facing the ray.
  bool hit() const { return geometry != kMiss; }
};

class RayCaster {
 public:
  // Builds the acceleration structure. `scene` must outlive the caster.
  static absl::StatusOr<std::unique_ptr<RayCaster>> Create(const Scene& scene);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  const Scene& scene() const { return scene_; }

  // The nearest hit along one ray within [tnear, tfar].
  Hit Cast(const Ray& ray) const;
  // Casts rays[i] into (*hits)[i] (resized) on `threads` threads (0: one
  // per core), in coherent streams.
  void CastAll(const std::vector<Ray>& rays, std::vector<Hit>* hits, int threads = 0) const;
  // Casts the rays make(0..n-1) on `threads` threads in coherent streams and
  // calls visit(i, ray, hit) for each, from the thread that cast it; no ray
  // or hit arrays are kept (what the sensors use).
  void CastEach(size_t n, int threads, const std::function<Ray(size_t)>& make,
                const std::function<void(size_t, const Ray&, const Hit&)>& visit) const;

 private:
  struct Impl;
  RayCaster(const Scene& scene, std::unique_ptr<Impl> impl);
  const Scene& scene_;
  std::unique_ptr<Impl> impl_;
};

// Runs fn(begin, end) over [0, n) in contiguous chunks on `threads` threads
// (0: one per core); returns when all are done.
void ParallelFor(size_t n, int threads, const std::function<void(size_t, size_t)>& fn);

}  // namespace percept::sim
