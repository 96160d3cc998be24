#include "core/sim/laser.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "core/sim/sensor_util.h"

namespace percept::sim {
namespace {

using internal::Return;

constexpr double kDeg = std::numbers::pi / 180;

absl::Status Bad(const char* field, const char* why) {
  return absl::InvalidArgumentError(absl::StrCat("laser option ", field, " ", why));
}

bool Probability(double p) { return p >= 0 && p <= 1; }

int Count(double span, double step) { return static_cast<int>(std::floor(span / step + 1e-9)) + 1; }

// One beam: range, reflectance and ground truth of the first surface that
// answers, passing through glass that does not.
Return Measure(const RayCaster& caster, const Ray& ray, Hit hit, const LaserOptions& o,
               internal::RayRandom& random) {
  Return r;
  if (!hit.hit()) return r;
  bool glass = caster.scene().surface(hit.geometry).material.transparent;
  if (glass && !random.Chance(o.glass_return_probability)) {
    hit = internal::CastOpaque(caster, ray, hit);  // One outcome per beam: it passes all panes.
    glass = false;
    if (!hit.hit()) return r;
  }
  const Surface& s = caster.scene().surface(hit.geometry);
  const float cosine = std::abs(hit.normal.dot(ray.direction));
  if (s.material.specular && random.Chance(o.specular_dropout_probability)) return r;
  const double reach = std::min(
      o.max_range, o.range_at_10_percent * std::sqrt(s.material.reflectance * cosine / 0.1));
  if (hit.t > reach || hit.t < o.min_range) return r;
  r.range = hit.t;
  r.intensity = std::clamp(static_cast<float>(s.material.reflectance * cosine *
                                              (1 + o.reflectance_noise * random.Normal())),
                           0.0f, 1.0f);
  if (glass) r.artifact = Artifact::kGlassSurface;
  internal::SetTruth(s, &r);
  return r;
}

}  // namespace

absl::Status LaserOptions::Validate() const {
  if (!(fov_deg > 0 && fov_deg <= 360)) return Bad("fov_deg", "must be in (0, 360]");
  if (!(angular_step_deg > 0 && angular_step_deg <= fov_deg)) {
    return Bad("angular_step_deg", "must be in (0, fov_deg]");
  }
  if (!(pitch_min_deg >= -90 && pitch_max_deg <= 90 && pitch_min_deg <= pitch_max_deg)) {
    return Bad("pitch_min_deg/pitch_max_deg", "must satisfy -90 <= min <= max <= 90");
  }
  if (!(pitch_step_deg > 0)) return Bad("pitch_step_deg", "must be > 0");
  if (!(range_sigma >= 0)) return Bad("range_sigma", "must be >= 0");
  if (!(min_range >= 0 && max_range > min_range))
    return Bad("max_range", "must be > min_range >= 0");
  if (!(range_at_10_percent > 0)) return Bad("range_at_10_percent", "must be > 0");
  if (!(reflectance_noise >= 0)) return Bad("reflectance_noise", "must be >= 0");
  if (!Probability(mixed_pixel_probability))
    return Bad("mixed_pixel_probability", "must be in [0, 1]");
  if (!(mixed_pixel_min_gap > 0)) return Bad("mixed_pixel_min_gap", "must be > 0");
  if (!Probability(glass_return_probability))
    return Bad("glass_return_probability", "must be in [0, 1]");
  if (!Probability(specular_dropout_probability)) {
    return Bad("specular_dropout_probability", "must be in [0, 1]");
  }
  if (threads < 0) return Bad("threads", "must be >= 0");
  const double beams =
      Count(fov_deg, angular_step_deg) * 1.0 * Count(pitch_max_deg - pitch_min_deg, pitch_step_deg);
  if (beams > 1e8) return Bad("angular_step_deg/pitch_step_deg", "give more than 1e8 beams");
  return absl::OkStatus();
}

ParamList LaserOptions::Params() {
  return {{"fov_deg", &fov_deg},
          {"angular_step_deg", &angular_step_deg},
          {"pitch_min_deg", &pitch_min_deg},
          {"pitch_max_deg", &pitch_max_deg},
          {"pitch_step_deg", &pitch_step_deg},
          {"range_sigma", &range_sigma},
          {"max_range", &max_range},
          {"range_at_10_percent", &range_at_10_percent},
          {"min_range", &min_range},
          {"reflectance_noise", &reflectance_noise},
          {"mixed_pixel_probability", &mixed_pixel_probability},
          {"mixed_pixel_min_gap", &mixed_pixel_min_gap},
          {"glass_return_probability", &glass_return_probability},
          {"specular_dropout_probability", &specular_dropout_probability},
          {"organized", &organized},
          {"threads", &threads}};
}

absl::StatusOr<SensorOutput> ScanLaser(const RayCaster& caster, const Eigen::Isometry3d& pose,
                                       const LaserOptions& o) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  const int beams = Count(o.fov_deg, o.angular_step_deg);
  const int lines = Count(o.pitch_max_deg - o.pitch_min_deg, o.pitch_step_deg);
  std::vector<Eigen::Vector3f> yaw(beams), pitch(lines);  // Per beam and line factors.
  for (int b = 0; b < beams; ++b) {
    const double a = (-o.fov_deg / 2 + b * o.angular_step_deg) * kDeg;
    yaw[b] = Eigen::Vector3f(std::cos(a), std::sin(a), std::cos(a));
  }
  for (int l = 0; l < lines; ++l) {
    const double a = (o.pitch_min_deg + l * o.pitch_step_deg) * kDeg;
    pitch[l] = Eigen::Vector3f(std::cos(a), 1, std::sin(a));
  }
  const Eigen::Matrix3f rotation = pose.linear().cast<float>();
  const Eigen::Vector3f origin = pose.translation().cast<float>();
  const internal::RayFn rays = [&](size_t i) {
    Ray ray;
    ray.origin = origin;
    ray.direction = rotation * yaw[i % beams].cwiseProduct(pitch[i / beams]);
    return ray;
  };
  internal::Returns returns(static_cast<size_t>(beams) * lines);
  caster.CastEach(returns.size(), o.threads, rays, [&](size_t i, const Ray& ray, const Hit& hit) {
    internal::RayRandom random(o.seed, i);
    returns[i] = Measure(caster, ray, hit, o, random);
  });
  internal::MixEdges(&returns, beams, lines, /*rows_only=*/true, o.mixed_pixel_min_gap,
                     o.mixed_pixel_probability, o.seed, 1, o.threads);
  ParallelFor(returns.size(), o.threads, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      if (!returns[i].valid()) continue;
      internal::RayRandom random(o.seed, i, 2);
      returns[i].range += static_cast<float>(o.range_sigma * random.Normal());
    }
  });
  SensorOutput out;
  out.sensor = "laser";
  out.pose = pose;
  out.rays = returns.size();
  out.cloud =
      internal::BuildCloud(rays, returns, beams, lines, o.organized, {"reflectance"}, o.threads);
  out.cloud.frame_id = "world";
  out.cloud.sensor_origin = pose;
  return out;
}

}  // namespace percept::sim
