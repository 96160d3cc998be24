#include "core/sim/sensor_util.h"

#include <algorithm>
#include <cstring>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"

namespace percept::sim {

CameraModel CameraModel::FromFov(std::string name, int width, int height, double hfov_deg,
                                 const Eigen::Isometry3d& pose) {
  CameraModel c;
  c.name = std::move(name);
  c.width = width;
  c.height = height;
  c.fx = c.fy = (width / 2.0) / std::tan(hfov_deg * std::numbers::pi / 360);
  c.cx = (width - 1) / 2.0;
  c.cy = (height - 1) / 2.0;
  c.pose = pose;
  return c;
}

Eigen::Vector3f CameraModel::PixelRay(double u, double v) const {
  const Eigen::Vector3d local((u - cx) / fx, (v - cy) / fy, 1.0);
  return (pose.linear() * local.normalized()).cast<float>();
}

bool CameraModel::Project(const Eigen::Vector3d& world, Eigen::Vector2d* pixel,
                          double* depth) const {
  const Eigen::Vector3d p = pose.inverse() * world;
  if (p.z() <= 1e-6) return false;
  *pixel = Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
  *depth = p.z();
  return true;
}

namespace internal {
namespace {

struct Layout {
  std::vector<std::pair<std::string, cloud::DataType>> fields;
  int intensity = -1, confidence = -1, rgba = -1, temperature = -1, label = -1;
};

Layout MakeLayout(const Channels& c) {
  using cloud::DataType;
  Layout l;
  l.fields = {{"x", DataType::kFloat32}, {"y", DataType::kFloat32}, {"z", DataType::kFloat32}};
  const auto add = [&](const std::string& name, DataType type) {
    l.fields.emplace_back(name, type);
    return static_cast<int>(l.fields.size() - 1);
  };
  if (!c.intensity.empty()) l.intensity = add(c.intensity, DataType::kFloat32);
  if (c.confidence) l.confidence = add("confidence", DataType::kFloat32);
  if (c.rgba) l.rgba = add("rgba", DataType::kUint32);
  if (c.temperature) l.temperature = add("temperature", DataType::kFloat32);
  l.label = add("label", DataType::kInt32);
  add("instance", DataType::kInt32);
  add("artifact", DataType::kUint8);
  return l;
}

void Put(uint8_t* point, const cloud::PointCloud& cloud, int field, const void* value,
         size_t bytes) {
  if (field >= 0) std::memcpy(point + cloud.fields[field].offset, value, bytes);
}

void WritePoint(const Layout& l, const cloud::PointCloud& cloud, const Ray& ray, const Return& r,
                uint8_t* out) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Eigen::Vector3f p(nan, nan, nan);
  if (r.valid()) p = ray.origin + r.range * ray.direction;
  std::memcpy(out, p.data(), 12);
  Put(out, cloud, l.intensity, &r.intensity, 4);
  Put(out, cloud, l.confidence, &r.confidence, 4);
  Put(out, cloud, l.rgba, &r.rgba, 4);
  Put(out, cloud, l.temperature, &r.temperature, 4);
  const int32_t label = r.valid() ? r.label : 0, instance = r.valid() ? r.instance : 0;
  Put(out, cloud, l.label, &label, 4);
  Put(out, cloud, l.label + 1, &instance, 4);
  Put(out, cloud, l.label + 2, &r.artifact, 1);
}

}  // namespace

cloud::PointCloud BuildCloud(const RayFn& rays, const Returns& returns, uint32_t width,
                             uint32_t height, bool organized, const Channels& channels,
                             int threads) {
  const Layout layout = MakeLayout(channels);
  std::vector<uint32_t> keep;
  if (!organized) {
    for (uint32_t i = 0; i < returns.size(); ++i) {
      if (returns[i].valid()) keep.push_back(i);
    }
    width = static_cast<uint32_t>(keep.size());
    height = 1;
  }
  cloud::PointCloud cloud = cloud::MakeCloud(width, height, layout.fields);
  ParallelFor(cloud.size(), threads, [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      const size_t i = organized ? k : keep[k];
      WritePoint(layout, cloud, rays(i), returns[i], cloud.PointData(k));
    }
  });
  cloud.is_dense = !organized;
  return cloud;
}

void MixEdges(Returns* returns, uint32_t width, uint32_t height, bool rows_only, double min_gap,
              double probability, uint64_t seed, uint64_t stream, int threads) {
  if (probability <= 0) return;
  std::vector<float> range(returns->size());
  for (size_t i = 0; i < range.size(); ++i) range[i] = (*returns)[i].range;
  const int dx[] = {1, -1, 0, 0}, dy[] = {0, 0, 1, -1};
  const int directions = rows_only ? 2 : 4;
  ParallelFor(height, threads, [&](size_t row_begin, size_t row_end) {
    for (uint32_t y = row_begin; y < row_end; ++y) {
      for (uint32_t x = 0; x < width; ++x) {
        const size_t i = static_cast<size_t>(y) * width + x;
        if (!std::isfinite(range[i])) continue;
        float best = 0;
        for (int d = 0; d < directions; ++d) {
          const int nx = static_cast<int>(x) + dx[d], ny = static_cast<int>(y) + dy[d];
          if (nx < 0 || ny < 0 || nx >= static_cast<int>(width) || ny >= static_cast<int>(height)) {
            continue;
          }
          const float other = range[static_cast<size_t>(ny) * width + nx];
          if (std::isfinite(other) && std::abs(other - range[i]) > std::abs(best)) {
            best = other - range[i];
          }
        }
        if (std::abs(best) <= min_gap) continue;
        RayRandom random(seed, i, stream);
        if (!random.Chance(probability)) continue;
        Return& r = (*returns)[i];
        r.range = range[i] + static_cast<float>(random.Uniform(0.1, 0.9)) * best;
        r.artifact = Artifact::kMixedPixel;
      }
    }
  });
}

absl::Status ValidateFrame(const char* sensor, int width, int height, double hfov_deg,
                           double min_range, double max_range) {
  const auto bad = [sensor](const char* what) {
    return absl::InvalidArgumentError(absl::StrCat(sensor, " option ", what));
  };
  if (width < 2 || height < 2 || width > 4096 || height > 4096) {
    return bad("width/height must be in [2, 4096]");
  }
  if (!(hfov_deg > 0 && hfov_deg < 170)) return bad("hfov_deg must be in (0, 170)");
  if (!(min_range >= 0 && max_range > min_range)) return bad("max_range must be > min_range >= 0");
  return absl::OkStatus();
}

Hit CastBeyond(const RayCaster& caster, Ray ray, float t) {
  ray.tnear = t + 1e-4f;
  return caster.Cast(ray);
}

Hit CastOpaque(const RayCaster& caster, const Ray& ray, Hit hit) {
  for (int layer = 0; hit.hit() && layer < 16; ++layer) {
    if (!caster.scene().surface(hit.geometry).material.transparent) return hit;
    hit = CastBeyond(caster, ray, hit.t);
  }
  return hit.hit() ? Hit{} : hit;
}

void SetTruth(const Surface& surface, Return* r) {
  r->label = surface.label;
  r->instance = surface.instance;
}

RayFn CameraRays(const CameraModel& camera) {
  const Eigen::Vector3f origin = camera.pose.translation().cast<float>();
  return [camera, origin](size_t i) {
    Ray r;
    r.origin = origin;
    r.direction = camera.PixelRay(static_cast<double>(i % camera.width),
                                  static_cast<double>(i / camera.width));
    return r;
  };
}

cv::Mat DepthImage(const CameraModel& camera, const RayFn& rays, const Returns& returns) {
  cv::Mat depth(camera.height, camera.width, CV_16UC1, cv::Scalar(0));
  const Eigen::Vector3f axis = camera.pose.linear().col(2).cast<float>();
  for (size_t i = 0; i < returns.size(); ++i) {
    if (!returns[i].valid()) continue;
    const double mm = 1000.0 * returns[i].range * rays(i).direction.dot(axis);
    depth.at<uint16_t>(static_cast<int>(i / camera.width), static_cast<int>(i % camera.width)) =
        static_cast<uint16_t>(std::clamp(std::lround(mm), 0L, 65535L));
  }
  return depth;
}

uint32_t PackColor(const Eigen::Vector3f& linear) {
  uint32_t out = 0xFF000000u;
  for (int k = 0; k < 3; ++k) {
    const float s = std::pow(std::clamp(linear[k], 0.0f, 1.0f), 1.0f / 2.2f);
    out |= static_cast<uint32_t>(std::lround(s * 255)) << (16 - 8 * k);
  }
  return out;
}

}  // namespace internal
}  // namespace percept::sim
