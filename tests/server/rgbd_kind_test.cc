// The RGBD_MRF and GEOMETRIC kinds: training through the kind adapter,
// loading, labeling an organized RGB-D cloud with segments, and clear
// errors for bad models and clouds.
#include <gtest/gtest.h>

#include "core/rgbd/datasets.h"
#include "core/sim/simulate.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

// A simulated room as the Train RPC hands it over: raw labels mapped to
// the classes wall, ground, object.
cloud::LabeledCloud RoomCloud(uint64_t seed) {
  auto s = sim::Simulate({"room", "kinect", seed, {}});
  EXPECT_TRUE(s.ok()) << s.status();
  auto truth = rgbd::SimRoomFrame(seed);
  EXPECT_TRUE(truth.ok());
  return {s->output.cloud, truth->truth, "room " + std::to_string(seed)};
}

const std::vector<std::string> kClasses = {"wall", "ground", "object"};

TEST(RgbdKinds, GeometricNeedsNoDataAndLabelsWithSegments) {
  auto kind = FindKind(v1::GEOMETRIC);
  ASSERT_TRUE(kind.ok()) << kind.status();
  EXPECT_EQ((*kind)->ValidateParameters({{"bogus", "1"}}).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ((*kind)->ValidateParameters({{"voxel_size", "-1"}}).code(),
            absl::StatusCode::kInvalidArgument);
  auto model = (*kind)->Train({}, {}, {{"voxel_size", "0.02"}}, {});
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(model->info().class_names_size(), 3);
  auto runtime = LoadRuntime(*model);
  ASSERT_TRUE(runtime.ok()) << runtime.status();
  ASSERT_TRUE((*runtime)->CanLabel());
  const cloud::LabeledCloud room = RoomCloud(930001);
  auto labeling = (*runtime)->Label(room.cloud, {});
  ASSERT_TRUE(labeling.ok()) << labeling.status();
  ASSERT_EQ(labeling->labels.size(), room.cloud.size());
  ASSERT_EQ(labeling->segments.size(), room.cloud.size());
  size_t right = 0, scored = 0, in_segment = 0;
  for (size_t i = 0; i < room.labels.size(); ++i) {
    if (room.labels[i] < 0) continue;
    ++scored;
    right += labeling->labels[i] == room.labels[i] ? 1 : 0;
    in_segment += labeling->segments[i] >= 0 ? 1 : 0;
  }
  EXPECT_GT(static_cast<double>(right) / scored, 0.9);
  // Only tiny object groups (min_cluster_voxels) form no segment.
  EXPECT_GT(static_cast<double>(in_segment) / scored, 0.99);
  // An unorganized cloud is refused with the reason.
  cloud::PointCloud flat = room.cloud;
  flat.width = static_cast<uint32_t>(flat.size());
  flat.height = 1;
  flat.row_step = flat.width * flat.point_step;
  EXPECT_EQ((*runtime)->Label(flat, {}).status().code(), absl::StatusCode::kInvalidArgument);
  // Geometric parameters in an MRF model.
  v1::Model wrong = *model;
  wrong.mutable_info()->set_kind(v1::RGBD_MRF);
  EXPECT_EQ(LoadRuntime(wrong).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(RgbdKinds, MrfTrainsLoadsAndLabels) {
  auto kind = FindKind(v1::RGBD_MRF);
  ASSERT_TRUE(kind.ok()) << kind.status();
  const Parameters params = {{"words", "40"}, {"regularization", "0.2"}};
  ASSERT_TRUE((*kind)->ValidateParameters(params).ok());
  std::vector<cloud::LabeledCloud> data = {RoomCloud(930011), RoomCloud(930012), RoomCloud(930013)};
  EXPECT_EQ((*kind)->Train(data, {"a", "b", "c"}, params, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  auto model = (*kind)->Train(data, kClasses, params, {});
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(model->info().hyper_parameters().at("normals"), "0.2");
  // Stored and loaded back as the server does.
  v1::Model stored;
  ASSERT_TRUE(stored.ParseFromString(model->SerializeAsString()));
  auto runtime = LoadRuntime(stored);
  ASSERT_TRUE(runtime.ok()) << runtime.status();
  const cloud::LabeledCloud room = RoomCloud(930021);
  auto labeling = (*runtime)->Label(room.cloud, {});
  ASSERT_TRUE(labeling.ok()) << labeling.status();
  ASSERT_EQ(labeling->labels.size(), room.cloud.size());
  ASSERT_EQ(labeling->segments.size(), room.cloud.size());
  for (float c : labeling->confidence) {
    ASSERT_GE(c, 0.f);
    ASSERT_LE(c, 1.f);
  }
  // A corrupt table is refused at load time.
  v1::Model broken = stored;
  broken.mutable_rgbd_mrf()->mutable_pair_cost()->RemoveLast();
  EXPECT_EQ(LoadRuntime(broken).status().code(), absl::StatusCode::kInvalidArgument);
  broken = stored;
  broken.mutable_rgbd_mrf()->set_version(99);
  EXPECT_EQ(LoadRuntime(broken).status().code(), absl::StatusCode::kInvalidArgument);
  broken = stored;
  broken.mutable_info()->clear_class_names();
  EXPECT_EQ(LoadRuntime(broken).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::server::kinds
