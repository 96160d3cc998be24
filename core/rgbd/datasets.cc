#include "core/rgbd/datasets.h"

#include <cmath>
#include <filesystem>

#include "core/cloud/io.h"
#include "core/sim/labels.h"
#include "core/sim/simulate.h"

namespace percept::rgbd {
namespace {

template <typename ClassOf>
absl::StatusOr<LabeledFrame> Labeled(const cloud::PointCloud& cloud, ClassOf class_of,
                                     std::string source) {
  auto frame = FrameFromCloud(cloud);
  if (!frame.ok()) return frame.status();
  auto raw = cloud::ReadIntField(cloud, "label");
  if (!raw.ok()) return raw.status();
  LabeledFrame f{*std::move(frame), {}, std::move(source)};
  f.truth.resize(raw->size());
  const int w = f.frame.width();
  for (size_t i = 0; i < raw->size(); ++i) {
    const bool depth = std::isfinite(
        f.frame.points.at<cv::Vec3f>(static_cast<int>(i / w), static_cast<int>(i % w))[2]);
    f.truth[i] = depth ? class_of((*raw)[i]) : -1;
  }
  return f;
}

}  // namespace

absl::StatusOr<LabeledFrame> SimRoomFrame(uint64_t seed) {
  auto s = sim::Simulate({"room", "kinect", seed, {}});
  if (!s.ok()) return s.status();
  namespace room = sim::labels::room;
  return Labeled(
      s->output.cloud,
      [](int32_t l) -> int32_t {
        if (l == room::kWall) return kWall;
        if (l == room::kGround) return kGround;
        if (l == room::kObject || l == room::kFurniture) return kObject;
        return -1;
      },
      "room seed " + std::to_string(seed));
}

absl::StatusOr<LabeledFrame> MosdFrame(const std::string& path) {
  auto cloud = cloud::ReadPcd(path);
  if (!cloud.ok()) return cloud.status();
  return Labeled(
      *cloud,
      [](int32_t l) -> int32_t {
        if (l >= 1 && l <= 9) return kGround;
        if (l >= 20) return kObject;
        return -1;
      },
      std::filesystem::path(path).stem().string());
}

}  // namespace percept::rgbd
