#include "core/rgbd/frame.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"

namespace percept::rgbd {
namespace {

constexpr int kMinDepthPixels = 100;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

absl::Status NoDepth(int valid) {
  return absl::InvalidArgumentError(absl::StrCat("no depth: only ", valid,
                                                 " pixels have a measurement (need at least ",
                                                 kMinDepthPixels, ")"));
}

// Least-squares fit of u = f * x / z + c over the valid pixels; false when degenerate.
bool FitIntrinsics(const cv::Mat& points, Intrinsics* k) {
  Eigen::Matrix2d au = Eigen::Matrix2d::Zero(), av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  int n = 0;
  for (int v = 0; v < points.rows; v += 2) {
    for (int u = 0; u < points.cols; u += 2) {
      const cv::Vec3f p = points.at<cv::Vec3f>(v, u);
      if (!(p[2] > 1e-3f)) continue;
      const Eigen::Vector2d xu(p[0] / p[2], 1), xv(p[1] / p[2], 1);
      au += xu * xu.transpose();
      bu += xu * u;
      av += xv * xv.transpose();
      bv += xv * v;
      ++n;
    }
  }
  if (n < 10) return false;
  const Eigen::Vector2d pu = au.ldlt().solve(bu), pv = av.ldlt().solve(bv);
  *k = {pu[0], pv[0], pu[1], pv[1]};
  return std::isfinite(k->fx) && std::isfinite(k->fy) && k->fx > 0 && k->fy > 0;
}

}  // namespace

int Frame::ValidDepthPixels() const {
  int n = 0;
  for (int v = 0; v < points.rows; ++v) {
    const cv::Vec3f* row = points.ptr<cv::Vec3f>(v);
    for (int u = 0; u < points.cols; ++u) n += std::isfinite(row[u][2]) ? 1 : 0;
  }
  return n;
}

absl::StatusOr<Frame> FrameFromCloud(const cloud::PointCloud& cloud) {
  if (auto st = cloud.Validate(); !st.ok()) return st;
  if (!cloud.organized()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cloud: an organized RGB-D cloud is required (height > 1), got height ", cloud.height));
  }
  const cloud::Field* rgb = cloud.FindField("rgb");
  if (rgb == nullptr) rgb = cloud.FindField("rgba");
  if (rgb == nullptr || cloud::SizeOf(rgb->datatype) != 4) {
    return absl::InvalidArgumentError("cloud: field rgb or rgba (4 bytes, packed) is required");
  }
  auto xyz = cloud::ReadPoints(cloud);
  if (!xyz.ok()) return xyz.status();
  Frame f;
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
  f.color.create(h, w, CV_8UC3);
  f.points.create(h, w, CV_32FC3);
  f.camera_to_world = cloud.sensor_origin;
  const Eigen::Isometry3f to_camera = cloud.sensor_origin.inverse().cast<float>();
  int valid = 0;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const int v = static_cast<int>(i / cloud.width), u = static_cast<int>(i % cloud.width);
    uint32_t packed;
    std::memcpy(&packed, cloud.PointData(i) + rgb->offset, 4);
    f.color.at<cv::Vec3b>(v, u) =
        cv::Vec3b(packed & 0xff, (packed >> 8) & 0xff, (packed >> 16) & 0xff);
    const Eigen::Vector3f& p = (*xyz)[i];
    cv::Vec3f& out = f.points.at<cv::Vec3f>(v, u);
    if (p.allFinite()) {
      const Eigen::Vector3f c = to_camera * p;
      if (c.z() > 0) {
        out = cv::Vec3f(c.x(), c.y(), c.z());
        ++valid;
        continue;
      }
    }
    out = cv::Vec3f(kNaN, kNaN, kNaN);
  }
  if (valid < kMinDepthPixels) return NoDepth(valid);
  if (!FitIntrinsics(f.points, &f.intrinsics)) {
    return absl::InvalidArgumentError(
        "cloud: the points do not project like a pinhole camera (intrinsics fit failed)");
  }
  return f;
}

absl::StatusOr<Frame> FrameFromImages(const cv::Mat& color, const cv::Mat& depth,
                                      const Intrinsics& k,
                                      const Eigen::Isometry3d& camera_to_world) {
  if (color.empty() || color.type() != CV_8UC3) {
    return absl::InvalidArgumentError("color: an 8-bit 3-channel (BGR) image is required");
  }
  if (depth.type() != CV_32FC1 && depth.type() != CV_16UC1) {
    return absl::InvalidArgumentError("depth: CV_32FC1 (metres) or CV_16UC1 (mm) is required");
  }
  if (depth.size() != color.size()) {
    return absl::InvalidArgumentError(absl::StrCat("depth: size ", depth.cols, "x", depth.rows,
                                                   " differs from color ", color.cols, "x",
                                                   color.rows));
  }
  if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.cx) && std::isfinite(k.cy))) {
    return absl::InvalidArgumentError("intrinsics: fx and fy must be > 0, cx and cy finite");
  }
  Frame f;
  f.color = color.clone();
  f.intrinsics = k;
  f.camera_to_world = camera_to_world;
  f.points.create(color.rows, color.cols, CV_32FC3);
  int valid = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float z =
          depth.type() == CV_32FC1 ? depth.at<float>(v, u) : depth.at<uint16_t>(v, u) * 0.001f;
      cv::Vec3f& out = f.points.at<cv::Vec3f>(v, u);
      if (!(z > 0) || !std::isfinite(z)) {
        out = cv::Vec3f(kNaN, kNaN, kNaN);
        continue;
      }
      out = cv::Vec3f(static_cast<float>((u - k.cx) * z / k.fx),
                      static_cast<float>((v - k.cy) * z / k.fy), z);
      ++valid;
    }
  }
  if (valid < kMinDepthPixels) return NoDepth(valid);
  return f;
}

cloud::PointCloud FrameToCloud(const Frame& frame) {
  using cloud::DataType;
  cloud::PointCloud c =
      cloud::MakeCloud(static_cast<uint32_t>(frame.width()), static_cast<uint32_t>(frame.height()),
                       {{"x", DataType::kFloat32},
                        {"y", DataType::kFloat32},
                        {"z", DataType::kFloat32},
                        {"rgba", DataType::kUint32}});
  c.sensor_origin = frame.camera_to_world;
  const Eigen::Isometry3f to_world = frame.camera_to_world.cast<float>();
  for (int v = 0; v < frame.height(); ++v) {
    for (int u = 0; u < frame.width(); ++u) {
      uint8_t* p = c.PointData(static_cast<size_t>(v) * frame.width() + u);
      const cv::Vec3f q = frame.points.at<cv::Vec3f>(v, u);
      Eigen::Vector3f w = Eigen::Vector3f::Constant(kNaN);
      if (std::isfinite(q[2])) w = to_world * Eigen::Vector3f(q[0], q[1], q[2]);
      std::memcpy(p, w.data(), 12);
      const cv::Vec3b b = frame.color.at<cv::Vec3b>(v, u);
      const uint32_t packed = b[0] | (b[1] << 8) | (b[2] << 16) | (0xffu << 24);
      std::memcpy(p + 12, &packed, 4);
    }
  }
  return c;
}

}  // namespace percept::rgbd
