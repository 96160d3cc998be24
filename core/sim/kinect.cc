#include "core/sim/kinect.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/sim/camera.h"
#include "core/sim/sensor_util.h"

namespace percept::sim {
namespace {

using internal::Return;

absl::Status Bad(const char* field, const char* why) {
  return absl::InvalidArgumentError(absl::StrCat("kinect option ", field, " ", why));
}

Return Hole(Artifact why) {
  Return r;
  r.artifact = why;
  return r;
}

// Depth z of the optical frame after disparity noise and quantization.
double MeasuredDepth(double z, double focal, const KinectOptions& o, internal::RayRandom& random) {
  const double fb = focal * o.baseline;
  double d = fb / z + o.sigma_coefficient * fb * random.Normal();
  if (o.disparity_subpixel > 0) d = std::round(d * o.disparity_subpixel) / o.disparity_subpixel;
  return d > 0 ? fb / d : std::numeric_limits<double>::infinity();
}

struct Rig {
  const RayCaster& caster;
  const KinectOptions& o;
  CameraModel camera;
  Eigen::Vector3f projector;
  Eigen::Vector3f axis;
};

Return Measure(const Rig& rig, const Ray& ray, const Hit& hit, internal::RayRandom& random) {
  const KinectOptions& o = rig.o;
  if (!hit.hit()) return Hole(Artifact::kNone);
  const Surface& s = rig.caster.scene().surface(hit.geometry);
  if (s.material.transparent) return Hole(Artifact::kTransparentHole);
  const float cosine = std::abs(hit.normal.dot(ray.direction));
  if (s.material.reflectance < o.dark_reflectance || cosine < o.grazing_cosine) {
    return Hole(Artifact::kDarkHole);
  }
  if (s.material.specular && random.Chance(o.specular_hole_probability)) {
    return Hole(Artifact::kSpecularHole);
  }
  const Eigen::Vector3f p = ray.origin + hit.t * ray.direction;
  if (o.shadows) {
    Ray back;
    back.origin = rig.projector;
    const Eigen::Vector3f to = p - rig.projector;
    const float distance = to.norm();
    back.direction = to / distance;
    back.tfar = distance - 2e-3f;
    if (rig.caster.Cast(back).hit()) return Hole(Artifact::kShadowHole);
  }
  const double cos_axis = ray.direction.dot(rig.axis);
  const double z = MeasuredDepth(hit.t * cos_axis, rig.camera.fx, o, random);
  if (!(z >= o.min_range && z <= o.max_range)) return Hole(Artifact::kNone);
  Return r;
  r.range = static_cast<float>(z / cos_axis);
  internal::SetTruth(s, &r);
  return r;
}

}  // namespace

absl::Status KinectOptions::Validate() const {
  if (absl::Status s =
          internal::ValidateFrame("kinect", width, height, hfov_deg, min_range, max_range);
      !s.ok()) {
    return s;
  }
  if (!(min_range > 0)) return Bad("min_range", "must be > 0");
  if (!(baseline > 0)) return Bad("baseline", "must be > 0");
  if (!(sigma_coefficient >= 0)) return Bad("sigma_coefficient", "must be >= 0");
  if (disparity_subpixel < 0) return Bad("disparity_subpixel", "must be >= 0");
  if (!(dark_reflectance >= 0 && grazing_cosine >= 0 && grazing_cosine < 1)) {
    return Bad("dark_reflectance/grazing_cosine", "must be >= 0 (grazing_cosine < 1)");
  }
  if (!(specular_hole_probability >= 0 && specular_hole_probability <= 1)) {
    return Bad("specular_hole_probability", "must be in [0, 1]");
  }
  if (!(color_noise >= 0)) return Bad("color_noise", "must be >= 0");
  if (threads < 0) return Bad("threads", "must be >= 0");
  return absl::OkStatus();
}

ParamList KinectOptions::Params() {
  return {{"width", &width},
          {"height", &height},
          {"hfov_deg", &hfov_deg},
          {"min_range", &min_range},
          {"max_range", &max_range},
          {"baseline", &baseline},
          {"sigma_coefficient", &sigma_coefficient},
          {"disparity_subpixel", &disparity_subpixel},
          {"dark_reflectance", &dark_reflectance},
          {"grazing_cosine", &grazing_cosine},
          {"specular_hole_probability", &specular_hole_probability},
          {"shadows", &shadows},
          {"color_noise", &color_noise},
          {"threads", &threads}};
}

absl::StatusOr<SensorOutput> CaptureKinect(const RayCaster& caster, const Eigen::Isometry3d& pose,
                                           const KinectOptions& o) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  SensorOutput out;
  out.sensor = "kinect";
  out.pose = pose;
  const Rig rig{caster, o, CameraModel::FromFov("kinect", o.width, o.height, o.hfov_deg, pose),
                (pose * Eigen::Vector3d(o.baseline, 0, 0)).cast<float>(),
                pose.linear().col(2).cast<float>()};
  const internal::RayFn rays = internal::CameraRays(rig.camera);
  internal::Returns returns(static_cast<size_t>(o.width) * o.height);
  out.rays = returns.size() * (o.shadows ? 2 : 1);
  caster.CastEach(returns.size(), o.threads, rays, [&](size_t i, const Ray& ray, const Hit& hit) {
    internal::RayRandom random(o.seed, i);
    returns[i] = Measure(rig, ray, hit, random);
  });
  const cv::Mat color =
      RenderColor(caster, rig.camera, o.color_noise, o.seed, o.threads, &out.rays);
  for (size_t i = 0; i < returns.size(); ++i) {
    const cv::Vec3b c =
        color.at<cv::Vec3b>(static_cast<int>(i / o.width), static_cast<int>(i % o.width));
    returns[i].rgba = 0xFF000000u | (uint32_t{c[2]} << 16) | (uint32_t{c[1]} << 8) | c[0];
  }
  out.cameras.push_back(rig.camera);
  out.images.push_back({"depth", internal::DepthImage(rig.camera, rays, returns), "kinect"});
  out.images.push_back({"rgb", color, "kinect"});
  out.cloud = internal::BuildCloud(rays, returns, o.width, o.height, /*organized=*/true,
                                   {"", false, true, false}, o.threads);
  out.cloud.frame_id = "world";
  out.cloud.sensor_origin = pose;
  return out;
}

}  // namespace percept::sim
