#include "core/localize/render.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"

namespace percept::localize {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// laser <- optical: optical z forward = laser x, optical x right = laser -y,
// optical y down = laser -z; then yaw about z and pitch about the turned y.
Eigen::Isometry3d LaserFromCamera(const VirtualCamera& c) {
  Eigen::Matrix3d optical_axes;
  optical_axes.col(0) = -Eigen::Vector3d::UnitY();
  optical_axes.col(1) = -Eigen::Vector3d::UnitZ();
  optical_axes.col(2) = Eigen::Vector3d::UnitX();
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(c.yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(-c.pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = turn * optical_axes;
  return pose;
}

uint8_t DepthGrey(double range, const RenderOptions& o) {
  const double g = 255.0 * (1.0 - (range - o.near) / (o.far - o.near));
  return static_cast<uint8_t>(std::clamp(std::lround(g), 1L, 255L));
}

uint8_t ReflectanceGrey(double value, const RenderOptions& o) {
  return static_cast<uint8_t>(
      std::lround(255.0 * std::clamp(value / o.reflectance_scale, 0.0, 1.0)));
}

}  // namespace

absl::Status VirtualCamera::Validate() const {
  if (!(yaw_deg > -180 && yaw_deg <= 180))
    return absl::InvalidArgumentError("camera yaw_deg must be in (-180, 180]");
  if (!(pitch_deg >= -80 && pitch_deg <= 80))
    return absl::InvalidArgumentError("camera pitch_deg must be in [-80, 80]");
  if (!(hfov_deg > 1 && hfov_deg < 170))
    return absl::InvalidArgumentError("camera hfov_deg must be in (1, 170)");
  if (width < 16 || width > 4096 || height < 16 || height > 4096)
    return absl::InvalidArgumentError("camera width and height must be in [16, 4096]");
  return absl::OkStatus();
}

double VirtualCamera::focal() const { return 0.5 * width / std::tan(0.5 * hfov_deg * kDegToRad); }

std::vector<VirtualCamera> RenderOptions::DefaultCameras() {
  std::vector<VirtualCamera> cameras;
  for (double yaw : {67.5, 22.5, -22.5, -67.5}) {
    VirtualCamera c;
    c.yaw_deg = yaw;
    cameras.push_back(c);
  }
  return cameras;
}

absl::Status RenderOptions::Validate() const {
  if (cameras.empty()) return absl::InvalidArgumentError("render cameras must not be empty");
  for (const VirtualCamera& c : cameras) {
    if (absl::Status s = c.Validate(); !s.ok()) return s;
  }
  if (splat_radius < 0 || splat_radius > 8)
    return absl::InvalidArgumentError("render splat_radius must be in [0, 8]");
  if (!(near > 0 && far > near))
    return absl::InvalidArgumentError("render near/far must satisfy 0 < near < far");
  if (!(reflectance_scale > 0))
    return absl::InvalidArgumentError("render reflectance_scale must be > 0");
  return absl::OkStatus();
}

bool RenderedView::Project(const Eigen::Vector3d& world, Eigen::Vector2d* pixel,
                           double* depth) const {
  const Eigen::Vector3d p = world_from_camera.inverse() * world;
  if (p.z() <= 1e-6) return false;
  const double f = camera.focal();
  *pixel = {f * p.x() / p.z() + 0.5 * (camera.width - 1),
            f * p.y() / p.z() + 0.5 * (camera.height - 1)};
  if (depth) *depth = p.z();
  return true;
}

absl::StatusOr<std::vector<RenderedView>> RenderPoints(const cloud::Points& points,
                                                       const std::vector<float>& reflectance,
                                                       const Eigen::Isometry3d& world_from_laser,
                                                       const RenderOptions& o) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  if (!reflectance.empty() && reflectance.size() != points.size())
    return absl::InvalidArgumentError("reflectance must have one value per point");
  std::vector<RenderedView> views;
  const Eigen::Vector3d origin = world_from_laser.translation();
  for (const VirtualCamera& c : o.cameras) {
    RenderedView v;
    v.camera = c;
    v.world_from_camera = world_from_laser * LaserFromCamera(c);
    v.range = cv::Mat(c.height, c.width, CV_32F, cv::Scalar(0));
    v.reflectance = cv::Mat(c.height, c.width, CV_32F, cv::Scalar(0));
    v.point = cv::Mat(c.height, c.width, CV_32S, cv::Scalar(-1));
    const Eigen::Isometry3d camera_from_world = v.world_from_camera.inverse();
    const double f = c.focal(), cx = 0.5 * (c.width - 1), cy = 0.5 * (c.height - 1);
    const int r = o.splat_radius;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!points[i].allFinite()) continue;
      const Eigen::Vector3d w = points[i].cast<double>();
      const Eigen::Vector3d p = camera_from_world * w;
      if (p.z() <= 1e-3) continue;
      const double range = (w - origin).norm();
      if (range > o.far) continue;
      const int u = static_cast<int>(std::lround(f * p.x() / p.z() + cx));
      const int vv = static_cast<int>(std::lround(f * p.y() / p.z() + cy));
      if (u < -r || vv < -r || u >= c.width + r || vv >= c.height + r) continue;
      for (int y = std::max(0, vv - r); y <= std::min(c.height - 1, vv + r); ++y) {
        float* rr = v.range.ptr<float>(y);
        for (int x = std::max(0, u - r); x <= std::min(c.width - 1, u + r); ++x) {
          if (rr[x] != 0 && rr[x] <= range) continue;
          rr[x] = static_cast<float>(range);
          v.reflectance.at<float>(y, x) = reflectance.empty() ? 0.f : reflectance[i];
          v.point.at<int>(y, x) = static_cast<int>(i);
        }
      }
    }
    v.depth8 = cv::Mat(c.height, c.width, CV_8U, cv::Scalar(0));
    v.reflectance8 = cv::Mat(c.height, c.width, CV_8U, cv::Scalar(0));
    for (int y = 0; y < c.height; ++y) {
      for (int x = 0; x < c.width; ++x) {
        const float range = v.range.at<float>(y, x);
        if (range == 0) continue;
        v.depth8.at<uint8_t>(y, x) = DepthGrey(range, o);
        const float refl = v.reflectance.at<float>(y, x);
        v.reflectance8.at<uint8_t>(y, x) = std::isfinite(refl) ? ReflectanceGrey(refl, o) : 0;
      }
    }
    views.push_back(std::move(v));
  }
  return views;
}

absl::StatusOr<std::vector<RenderedView>> Render(const cloud::PointCloud& cloud,
                                                 const RenderOptions& options,
                                                 bool require_reflectance) {
  if (absl::Status s = cloud.Validate(); !s.ok()) return s;
  auto points = cloud::ReadPoints(cloud);
  if (!points.ok()) return points.status();
  std::vector<float> reflectance;
  const char* field = cloud.HasField("reflectance") ? "reflectance"
                      : cloud.HasField("intensity") ? "intensity"
                                                    : nullptr;
  if (field) {
    auto values = cloud::ReadFloatField(cloud, field);
    if (!values.ok()) return values.status();
    reflectance = std::move(*values);
  } else if (require_reflectance) {
    return absl::InvalidArgumentError(
        "cloud has no 'reflectance' (or 'intensity') field; the reflectance cascade needs one");
  }
  return RenderPoints(*points, reflectance, cloud.sensor_origin, options);
}

std::vector<int> PointsInBox(const cloud::Points& points, const RenderedView& view,
                             const cv::Rect& box, double depth_margin) {
  const cv::Rect inside = box & cv::Rect(0, 0, view.camera.width, view.camera.height);
  double limit = std::numeric_limits<double>::infinity(), nearest = 0;
  if (depth_margin > 0 && !inside.empty()) {
    const cv::Rect centre(inside.x + inside.width / 3, inside.y + inside.height / 3,
                          std::max(1, inside.width / 3), std::max(1, inside.height / 3));
    std::vector<float> ranges;
    for (int y = centre.y; y < centre.y + centre.height; ++y)
      for (int x = centre.x; x < centre.x + centre.width; ++x)
        if (const float r = view.range.at<float>(y, x); r > 0) ranges.push_back(r);
    if (!ranges.empty()) {
      std::nth_element(ranges.begin(), ranges.begin() + ranges.size() / 4, ranges.end());
      limit = ranges[ranges.size() / 4] + depth_margin;
      nearest = ranges[ranges.size() / 4] - 0.5 * depth_margin;
    }
  }
  std::vector<int> indices;
  const Eigen::Vector3d origin = view.world_from_camera.translation();
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    Eigen::Vector2d px;
    if (!view.Project(points[i].cast<double>(), &px, nullptr)) continue;
    if (px.x() < box.x - 0.5 || px.x() >= box.x + box.width - 0.5 || px.y() < box.y - 0.5 ||
        px.y() >= box.y + box.height - 0.5)
      continue;
    const double range = (points[i].cast<double>() - origin).norm();
    if (range > limit || range < nearest) continue;
    indices.push_back(static_cast<int>(i));
  }
  return indices;
}

}  // namespace percept::localize
