// The KITCHEN_CRF kind: its adapter is registered, loads only consistent
// models, and a runtime labels points and returns the semantic map.
#include <gtest/gtest.h>

#include "core/kitchen/semantic_map.h"
#include "server/kinds/kind.h"
#include "tests/core/kitchen/synthetic.h"

namespace percept::server::kinds {
namespace {

v1::Model ZeroKitchenModel() {
  const kitchen::KitchenModel m(
      kitchen::Crf(kitchen::HorizontalLabels(), kitchen::kHorizontalFeatures),
      kitchen::Crf(kitchen::VerticalLabels(), kitchen::kVerticalFeatures),
      kitchen::Crf(kitchen::FurnitureLabels(), kitchen::kFurnitureFeatures), kitchen::MapOptions{});
  v1::Model model = NewModel(v1::KITCHEN_CRF, {}, kitchen::MapClasses());
  m.ToProto(model.mutable_kitchen_crf());
  return model;
}

TEST(KitchenKind, IsRegisteredAndValidatesParameters) {
  auto kind = FindKind(v1::KITCHEN_CRF);
  ASSERT_TRUE(kind.ok());
  EXPECT_EQ((*kind)->kind(), v1::KITCHEN_CRF);
  EXPECT_TRUE((*kind)->ValidateParameters({{"planes.coarse_cell", "0.06"}}).ok());
  EXPECT_EQ((*kind)->ValidateParameters({{"nope", "1"}}).code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(KitchenKind, LoadRejectsOtherParamsAndWrongClasses) {
  v1::Model other = ZeroKitchenModel();
  other.mutable_bln();  // Another kind's params replace the oneof.
  EXPECT_EQ(LoadRuntime(other).status().code(), absl::StatusCode::kInvalidArgument);
  v1::Model classes = ZeroKitchenModel();
  classes.mutable_info()->set_class_names(0, "sofa");
  EXPECT_EQ(LoadRuntime(classes).status().code(), absl::StatusCode::kInvalidArgument);
  v1::Model weights = ZeroKitchenModel();
  weights.mutable_kitchen_crf()->mutable_vertical()->clear_weights();
  EXPECT_EQ(LoadRuntime(weights).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(KitchenKind, LabelsPointsAndReturnsTheSemanticMap) {
  auto runtime = LoadRuntime(ZeroKitchenModel());
  ASSERT_TRUE(runtime.ok()) << runtime.status();
  ASSERT_TRUE((*runtime)->CanLabel());
  const cloud::PointCloud room =
      cloud::FromPoints(kitchen::testing::BoxRoom({4, 3, 2.5f}, 0.03f, 0.002f, 1));
  auto labeling = (*runtime)->Label(room, CancelToken());
  ASSERT_TRUE(labeling.ok()) << labeling.status();
  ASSERT_EQ(labeling->labels.size(), room.size());
  ASSERT_TRUE(labeling->semantic_map);
  EXPECT_EQ(labeling->semantic_map->regions_size(), 6);
  EXPECT_EQ(labeling->semantic_map->surfaces_size(), 6);
  EXPECT_GT(labeling->semantic_map->surfaces(0).triangles_size(), 0);
  // An empty cloud is a clear error, not a crash.
  EXPECT_EQ((*runtime)->Label(cloud::FromPoints({}), CancelToken()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::server::kinds
