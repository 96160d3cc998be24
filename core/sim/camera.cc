#include "core/sim/camera.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/sim/sensor_util.h"

namespace percept::sim {
namespace {

constexpr float kAmbientLight = 0.35f;

// Lit colour seen along `ray` at `hit`, looking through up to two panes.
Eigen::Vector3f Shade(const RayCaster& caster, const Ray& ray, Hit hit, int depth = 0) {
  if (!hit.hit()) return Eigen::Vector3f(0.08f, 0.08f, 0.09f);
  const Material& m = caster.scene().surface(hit.geometry).material;
  const Eigen::Vector3f p = ray.origin + hit.t * ray.direction;
  const float cosine = std::abs(hit.normal.dot(ray.direction));
  Eigen::Vector3f c = m.ColorAt(p) * (kAmbientLight + (1 - kAmbientLight) * cosine);
  if (m.specular) c += Eigen::Vector3f::Constant(0.6f * std::pow(cosine, 20.0f));
  if (m.transparent && depth < 2) {
    const Eigen::Vector3f behind =
        Shade(caster, ray, internal::CastBeyond(caster, ray, hit.t), depth + 1);
    c = 0.25f * c + 0.75f * behind;
  }
  return c;
}

bool PixelOf(const CameraModel& camera, const Eigen::Vector3d& world, int* u, int* v) {
  Eigen::Vector2d pixel;
  double depth;
  if (!camera.Project(world, &pixel, &depth)) return false;
  *u = static_cast<int>(std::lround(pixel.x()));
  *v = static_cast<int>(std::lround(pixel.y()));
  return *u >= 0 && *v >= 0 && *u < camera.width && *v < camera.height;
}

}  // namespace

absl::Status CameraOptions::Validate(const std::string& name) const {
  if (width < 1 || height < 1 || width > 8192 || height > 8192) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, " camera width/height must be in [1, 8192]"));
  }
  if (!(hfov_deg > 0 && hfov_deg < 170)) {
    return absl::InvalidArgumentError(absl::StrCat(name, " camera hfov_deg must be in (0, 170)"));
  }
  if (!(noise >= 0))
    return absl::InvalidArgumentError(absl::StrCat(name, " camera noise must be >= 0"));
  return absl::OkStatus();
}

ParamList CameraOptions::Params(const std::string& prefix) {
  return {{prefix + "width", &width},         {prefix + "height", &height},
          {prefix + "hfov_deg", &hfov_deg},   {prefix + "offset_x", &offset.x()},
          {prefix + "offset_y", &offset.y()}, {prefix + "offset_z", &offset.z()},
          {prefix + "noise", &noise}};
}

CameraModel MountCamera(const std::string& name, const CameraOptions& o,
                        const Eigen::Isometry3d& sensor_pose) {
  Eigen::Isometry3d pose = sensor_pose * Eigen::Translation3d(o.offset);
  return CameraModel::FromFov(name, o.width, o.height, o.hfov_deg, pose);
}

cv::Mat RenderColor(const RayCaster& caster, const CameraModel& camera, double noise, uint64_t seed,
                    int threads, uint64_t* rays) {
  cv::Mat image(camera.height, camera.width, CV_8UC3);
  const size_t n = static_cast<size_t>(camera.width) * camera.height;
  *rays += n;
  caster.CastEach(n, threads, internal::CameraRays(camera),
                  [&](size_t i, const Ray& ray, const Hit& hit) {
                    internal::RayRandom random(seed, i, 7);
                    const Eigen::Vector3f c =
                        Shade(caster, ray, hit) +
                        Eigen::Vector3f::Constant(static_cast<float>(noise * random.Normal()));
                    const uint32_t rgba = internal::PackColor(c);
                    image.at<cv::Vec3b>(static_cast<int>(i / camera.width),
                                        static_cast<int>(i % camera.width)) =
                        cv::Vec3b(rgba & 0xFF, (rgba >> 8) & 0xFF, (rgba >> 16) & 0xFF);
                  });
  return image;
}

cv::Mat RenderThermal(const RayCaster& caster, const CameraModel& camera, double noise,
                      uint64_t seed, int threads, uint64_t* rays) {
  cv::Mat image(camera.height, camera.width, CV_32FC1);
  const float ambient = caster.scene().ambient_temperature;
  const size_t n = static_cast<size_t>(camera.width) * camera.height;
  *rays += n;
  caster.CastEach(
      n, threads, internal::CameraRays(camera), [&](size_t i, const Ray&, const Hit& hit) {
        internal::RayRandom random(seed, i, 8);
        const float t =
            hit.hit() ? caster.scene().surface(hit.geometry).material.temperature : ambient;
        image.at<float>(static_cast<int>(i / camera.width), static_cast<int>(i % camera.width)) =
            t + static_cast<float>(noise * random.Normal());
      });
  return image;
}

cv::Mat ThermalToCentikelvin(const cv::Mat& celsius) {
  cv::Mat out;
  celsius.convertTo(out, CV_16UC1, 100.0, 27315.0);
  return out;
}

bool SampleColor(const cv::Mat& bgr, const CameraModel& camera, const Eigen::Vector3d& world,
                 uint32_t* rgba) {
  int u, v;
  if (!PixelOf(camera, world, &u, &v)) return false;
  const cv::Vec3b c = bgr.at<cv::Vec3b>(v, u);
  *rgba = 0xFF000000u | (uint32_t{c[2]} << 16) | (uint32_t{c[1]} << 8) | c[0];
  return true;
}

bool SampleFloat(const cv::Mat& image, const CameraModel& camera, const Eigen::Vector3d& world,
                 float* value) {
  int u, v;
  if (!PixelOf(camera, world, &u, &v)) return false;
  *value = image.at<float>(v, u);
  return true;
}

}  // namespace percept::sim
