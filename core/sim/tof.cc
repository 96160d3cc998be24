#include "core/sim/tof.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/sim/sensor_util.h"

namespace percept::sim {
namespace {

using internal::Return;

absl::Status Bad(const char* field, const char* why) {
  return absl::InvalidArgumentError(absl::StrCat("tof option ", field, " ", why));
}

bool Probability(double p) { return p >= 0 && p <= 1; }

double Amplitude(const TofOptions& o, const Material& m, float cosine, float range) {
  return o.amplitude_at_1m * m.reflectance * cosine / (static_cast<double>(range) * range);
}

// Amplitude noise, the amplitude and range limits, confidence.
Return Finish(const TofOptions& o, Return r, double confidence, internal::RayRandom& random) {
  if (!r.valid()) return r;
  r.intensity *= static_cast<float>(std::max(0.0, 1 + o.amplitude_noise * random.Normal()));
  if (r.intensity < o.min_amplitude || r.range < o.min_range || r.range > o.max_range) {
    Return none;
    none.artifact = r.intensity < o.min_amplitude ? Artifact::kDarkHole : Artifact::kNone;
    return none;
  }
  r.confidence =
      static_cast<float>(confidence * r.intensity / (r.intensity + o.confidence_half_amplitude));
  return r;
}

// A glass pixel whose light came back from the support behind the glass,
// displaced farther by 2-20 cm (below a table seen from above).
Return Displaced(const RayCaster& caster, const Ray& ray, const Hit& glass, const Surface& s,
                 const TofOptions& o, internal::RayRandom& random) {
  Return r;
  const Hit behind = internal::CastOpaque(caster, ray, glass);
  if (!behind.hit()) return r;
  const Material& support = caster.scene().surface(behind.geometry).material;
  const float cosine = std::abs(behind.normal.dot(ray.direction));
  r.range = behind.t +
            static_cast<float>(random.Uniform(o.glass_min_displacement, o.glass_max_displacement));
  r.intensity =
      static_cast<float>(o.glass_amplitude_factor * Amplitude(o, support, cosine, behind.t));
  r.artifact = Artifact::kGlassDisplaced;
  internal::SetTruth(s, &r);
  return Finish(o, r, 0.3, random);
}

// The pixel's return before flying pixels and range noise.
Return Measure(const RayCaster& caster, const Ray& ray, Hit hit, const TofOptions& o,
               internal::RayRandom& random) {
  Return r;
  double factor = 1, confidence = 1;
  const Surface* s = hit.hit() ? &caster.scene().surface(hit.geometry) : nullptr;
  if (s && s->material.transparent) {
    // One outcome per pixel at the first glass surface it meets.
    const double u = random.Uniform();
    if (u < o.glass_displaced_probability) return Displaced(caster, ray, hit, *s, o, random);
    if (u < o.glass_displaced_probability + o.glass_surface_probability) {
      factor = o.glass_amplitude_factor;
      r.artifact = Artifact::kGlassSurface;
      confidence = 0.3;
    } else {
      hit = internal::CastOpaque(caster, ray, hit);
      s = hit.hit() ? &caster.scene().surface(hit.geometry) : nullptr;
    }
  }
  if (!s) return r;
  const float cosine = std::abs(hit.normal.dot(ray.direction));
  r.range = hit.t;
  r.intensity = static_cast<float>(factor * Amplitude(o, s->material, cosine, hit.t));
  internal::SetTruth(*s, &r);
  if (s->material.specular) {
    confidence *= o.specular_confidence_factor;
    if (random.Chance(o.specular_stray_probability)) {
      r.range +=
          static_cast<float>(random.Uniform(-o.specular_stray_range, o.specular_stray_range));
      r.artifact = Artifact::kSpecularStray;
    }
  }
  return Finish(o, r, confidence, random);
}

void AddRangeNoise(const TofOptions& o, internal::Returns* returns) {
  for (size_t i = 0; i < returns->size(); ++i) {
    Return& r = (*returns)[i];
    if (!r.valid()) continue;
    if (r.artifact == Artifact::kMixedPixel) r.confidence *= 0.3f;
    const double sigma = std::min(
        o.max_sigma, o.sigma_reference * o.reference_amplitude / std::max(1.0f, r.intensity));
    internal::RayRandom random(o.seed, i, 3);
    r.range += static_cast<float>(sigma * random.Normal());
  }
}

// Colour and temperature per point from the registered cameras, and their images.
void Register(const RayCaster& caster, const internal::RayFn& rays, const TofOptions& o,
              internal::Returns* returns, SensorOutput* out) {
  const CameraModel rgb = MountCamera("rgb", o.rgb, out->pose);
  const CameraModel thermal = MountCamera("thermal", o.thermal, out->pose);
  const cv::Mat color = RenderColor(caster, rgb, o.rgb.noise, o.seed, o.threads, &out->rays);
  const cv::Mat heat =
      RenderThermal(caster, thermal, o.thermal.noise, o.seed, o.threads, &out->rays);
  for (size_t i = 0; i < returns->size(); ++i) {
    Return& r = (*returns)[i];
    if (!r.valid()) continue;
    const Ray ray = rays(i);
    const Eigen::Vector3d p = (ray.origin + r.range * ray.direction).cast<double>();
    if (!SampleColor(color, rgb, p, &r.rgba)) r.rgba = 0;
    if (!SampleFloat(heat, thermal, p, &r.temperature)) {
      r.temperature = std::numeric_limits<float>::quiet_NaN();
    }
  }
  out->images.push_back({"rgb", color, "rgb"});
  out->images.push_back({"thermal", ThermalToCentikelvin(heat), "thermal"});
  out->cameras.push_back(rgb);
  out->cameras.push_back(thermal);
}

cv::Mat ChannelImage(const CameraModel& camera, const internal::Returns& returns, bool confidence) {
  cv::Mat image(camera.height, camera.width, CV_16UC1, cv::Scalar(0));
  for (size_t i = 0; i < returns.size(); ++i) {
    if (!returns[i].valid()) continue;
    const double v = confidence ? returns[i].confidence * 65535.0 : returns[i].intensity;
    image.at<uint16_t>(static_cast<int>(i / camera.width), static_cast<int>(i % camera.width)) =
        static_cast<uint16_t>(std::clamp(std::lround(v), 0L, 65535L));
  }
  return image;
}

}  // namespace

absl::Status TofOptions::Validate() const {
  if (absl::Status s =
          internal::ValidateFrame("tof", width, height, hfov_deg, min_range, max_range);
      !s.ok()) {
    return s;
  }
  if (!(amplitude_at_1m > 0)) return Bad("amplitude_at_1m", "must be > 0");
  if (!(sigma_reference >= 0 && reference_amplitude > 0)) {
    return Bad("sigma_reference/reference_amplitude", "must be >= 0 and > 0");
  }
  if (!(max_sigma >= 0 && min_amplitude >= 0 && amplitude_noise >= 0)) {
    return Bad("max_sigma/min_amplitude/amplitude_noise", "must be >= 0");
  }
  if (!(confidence_half_amplitude > 0)) return Bad("confidence_half_amplitude", "must be > 0");
  if (!Probability(flying_pixel_probability))
    return Bad("flying_pixel_probability", "must be in [0, 1]");
  if (!(flying_pixel_min_gap > 0)) return Bad("flying_pixel_min_gap", "must be > 0");
  if (!Probability(glass_displaced_probability) || !Probability(glass_surface_probability) ||
      glass_displaced_probability + glass_surface_probability > 1) {
    return Bad("glass_displaced_probability/glass_surface_probability",
               "must be in [0, 1] with a sum <= 1");
  }
  if (!(glass_min_displacement >= 0 && glass_max_displacement >= glass_min_displacement)) {
    return Bad("glass_max_displacement", "must be >= glass_min_displacement >= 0");
  }
  if (!(glass_amplitude_factor >= 0)) return Bad("glass_amplitude_factor", "must be >= 0");
  if (!Probability(specular_stray_probability))
    return Bad("specular_stray_probability", "must be in [0, 1]");
  if (!(specular_stray_range >= 0 && specular_confidence_factor >= 0)) {
    return Bad("specular_stray_range/specular_confidence_factor", "must be >= 0");
  }
  if (threads < 0) return Bad("threads", "must be >= 0");
  if (absl::Status s = rgb.Validate("tof rgb"); !s.ok()) return s;
  return thermal.Validate("tof thermal");
}

ParamList TofOptions::Params() {
  ParamList p = {{"width", &width},
                 {"height", &height},
                 {"hfov_deg", &hfov_deg},
                 {"min_range", &min_range},
                 {"max_range", &max_range},
                 {"amplitude_at_1m", &amplitude_at_1m},
                 {"sigma_reference", &sigma_reference},
                 {"reference_amplitude", &reference_amplitude},
                 {"max_sigma", &max_sigma},
                 {"min_amplitude", &min_amplitude},
                 {"amplitude_noise", &amplitude_noise},
                 {"confidence_half_amplitude", &confidence_half_amplitude},
                 {"flying_pixel_probability", &flying_pixel_probability},
                 {"flying_pixel_min_gap", &flying_pixel_min_gap},
                 {"glass_displaced_probability", &glass_displaced_probability},
                 {"glass_surface_probability", &glass_surface_probability},
                 {"glass_min_displacement", &glass_min_displacement},
                 {"glass_max_displacement", &glass_max_displacement},
                 {"glass_amplitude_factor", &glass_amplitude_factor},
                 {"specular_stray_probability", &specular_stray_probability},
                 {"specular_stray_range", &specular_stray_range},
                 {"specular_confidence_factor", &specular_confidence_factor},
                 {"registered_cameras", &registered_cameras},
                 {"threads", &threads}};
  for (ParamList more : {rgb.Params("rgb_"), thermal.Params("thermal_")}) {
    p.insert(p.end(), more.begin(), more.end());
  }
  return p;
}

absl::StatusOr<SensorOutput> CaptureTof(const RayCaster& caster, const Eigen::Isometry3d& pose,
                                        const TofOptions& o) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  SensorOutput out;
  out.sensor = "tof";
  out.pose = pose;
  const CameraModel camera = CameraModel::FromFov("tof", o.width, o.height, o.hfov_deg, pose);
  const internal::RayFn rays = internal::CameraRays(camera);
  internal::Returns returns(static_cast<size_t>(o.width) * o.height);
  out.rays = returns.size();
  caster.CastEach(returns.size(), o.threads, rays, [&](size_t i, const Ray& ray, const Hit& hit) {
    internal::RayRandom random(o.seed, i);
    returns[i] = Measure(caster, ray, hit, o, random);
  });
  internal::MixEdges(&returns, o.width, o.height, /*rows_only=*/false, o.flying_pixel_min_gap,
                     o.flying_pixel_probability, o.seed, 1, o.threads);
  AddRangeNoise(o, &returns);
  if (o.registered_cameras) Register(caster, rays, o, &returns, &out);
  out.cameras.insert(out.cameras.begin(), camera);
  out.images.insert(out.images.begin(),
                    {{"depth", internal::DepthImage(camera, rays, returns), "tof"},
                     {"amplitude", ChannelImage(camera, returns, false), "tof"},
                     {"confidence", ChannelImage(camera, returns, true), "tof"}});
  out.cloud = internal::BuildCloud(rays, returns, o.width, o.height, /*organized=*/true,
                                   {"amplitude", true, o.registered_cameras, o.registered_cameras},
                                   o.threads);
  out.cloud.frame_id = "world";
  out.cloud.sensor_origin = pose;
  return out;
}

}  // namespace percept::sim
