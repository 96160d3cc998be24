// Internal to core/sim's sensors: deterministic per-ray random numbers, the
// point record sensors fill, its conversion to a cloud, and the edge mixing
// shared by the laser (mixed pixels) and the TOF camera (flying pixels).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "core/cloud/point_cloud.h"
#include "core/sim/ray_caster.h"
#include "core/sim/sensor.h"

namespace percept::sim::internal {

// Counter-based random numbers (splitmix64): the stream of ray i under seed s
// is the same whatever thread casts it, so scans are deterministic.
class RayRandom {
 public:
  RayRandom(uint64_t seed, uint64_t ray, uint64_t stream = 0)
      : state_(seed * 0x9E3779B97F4A7C15ull ^ (ray + 1) * 0xD1B54A32D192ED03ull ^
               (stream + 1) * 0x8CB92BA72F3D8DD7ull) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  bool Chance(double p) { return Uniform() < p; }
  // Standard normal (Marsaglia's polar method; every second call is free).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2 * Uniform() - 1;
      v = 2 * Uniform() - 1;
      s = u * u + v * v;
    } while (s >= 1 || s == 0);
    const double f = std::sqrt(-2 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

 private:
  uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// One measurement (a beam or a pixel) before it becomes a cloud point. 32
// bytes: a 1 M-ray scan's array stays under glibc's largest mmap threshold
// (32 MiB), so repeated scans reuse the heap instead of page-faulting fresh
// memory (which costs more than the sensor model on this machine).
struct Return {
  float range = std::numeric_limits<float>::quiet_NaN();  // Along the ray; NaN = none.
  float intensity = 0;                                    // Laser reflectance or TOF amplitude.
  float confidence = 0;                                   // TOF confidence [0, 1].
  uint32_t rgba = 0;
  float temperature = 0;  // Celsius.
  int32_t label = 0, instance = 0;
  Artifact artifact = Artifact::kNone;
  bool valid() const { return std::isfinite(range); }
};

// Leaves value-less constructed elements uninitialized: a sensor's array of
// returns is then first touched, page by page, by the threads that fill it
// (every element is assigned before it is read) instead of by one thread
// constructing it. Return is an aggregate, so its objects begin with the
// allocation.
template <typename T>
struct UninitializedAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <typename U>
  UninitializedAllocator(const UninitializedAllocator<U>&) {}
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    if constexpr (sizeof...(Args) > 0) ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using Returns = std::vector<Return, UninitializedAllocator<Return>>;

// Which optional channels a sensor writes.
struct Channels {
  std::string intensity;  // "reflectance" or "amplitude"; empty: none.
  bool confidence = false, rgba = false, temperature = false;
};

// The cloud of returns[i] along rays[i] (world frame): organized
// width x height with NaN for invalid returns, or unorganized without them.
using RayFn = std::function<Ray(size_t)>;

cloud::PointCloud BuildCloud(const RayFn& rays, const Returns& returns, uint32_t width,
                             uint32_t height, bool organized, const Channels& channels,
                             int threads = 0);

// Blends ranges across depth edges of an organized range image (row-major
// width x height, NaN = none): every return with a 4-neighbour (or, with
// `rows_only`, a neighbour in its row) farther or nearer by more than
// `min_gap` metres is, with `probability`, moved to a uniform blend between
// its range and that neighbour's and marked kMixedPixel. Uses the ranges
// from before the call; stream `stream` of RayRandom(seed, index).
void MixEdges(Returns* returns, uint32_t width, uint32_t height, bool rows_only, double min_gap,
              double probability, uint64_t seed, uint64_t stream, int threads = 0);

// Checks the frame options every camera-type sensor has: width and height
// in [2, 4096], hfov_deg in (0, 170), max_range > min_range >= 0. The
// message starts with "<sensor> option <field>".
absl::Status ValidateFrame(const char* sensor, int width, int height, double hfov_deg,
                           double min_range, double max_range);

// Casts again beyond a transparent hit: the next hit along `ray` after `t`.
Hit CastBeyond(const RayCaster& caster, Ray ray, float t);

// The first opaque surface at or beyond `hit` along `ray` (glass skipped).
Hit CastOpaque(const RayCaster& caster, const Ray& ray, Hit hit);

// Ground truth of the hit surface into r (label, instance).
void SetTruth(const Surface& surface, Return* r);

// The ray through pixel i (row-major) of `camera`.
RayFn CameraRays(const CameraModel& camera);

// CV_16UC1 depth (optical-frame z) in millimetres of camera returns; 0 = none.
cv::Mat DepthImage(const CameraModel& camera, const RayFn& rays, const Returns& returns);

// 0xAARRGGBB of a linear RGB colour in [0, 1] (sRGB gamma applied).
uint32_t PackColor(const Eigen::Vector3f& linear);

}  // namespace percept::sim::internal
