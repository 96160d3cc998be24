// Segmentation on synthetic scenes: the table, the objects on it, and the
// edge cases (no table, a table without objects, bad options).
#include "core/tabletop/segmentation.h"

#include <gtest/gtest.h>

#include "core/tabletop/scoring.h"
#include "tests/core/tabletop/synthetic_scene.h"

namespace percept::tabletop {
namespace {

using testing::MakeScene;

TEST(Segmentation, FindsTheTableAndEachBoxOnIt) {
  const auto scene = MakeScene(
      1.0f, {{{-0.2f, 0.1f, 0}, {0.1f, 0.08f, 0.15f}}, {{0.2f, 0.0f, 0}, {0.06f, 0.06f, 0.1f}}});
  auto seg = Segment(scene.cloud, {});
  ASSERT_TRUE(seg.ok()) << seg.status();
  ASSERT_TRUE(seg->table_found);
  EXPECT_GT(seg->normal.z(), 0.99f);  // Towards the sensor, which is above.
  EXPECT_NEAR(seg->d, 0, 0.003);
  EXPECT_GE(seg->hull.size(), 4u);
  ASSERT_EQ(seg->objects.size(), 2u);
  const auto score = ScoreSegmentation(seg->objects, scene.instance);
  EXPECT_EQ(score.matched, 2);
  for (const auto& o : seg->objects) {
    ASSERT_FALSE(o.components.empty());
    EXPECT_EQ(o.components.front().role, PointRole::kOutside);
  }
  EXPECT_EQ(seg->amplitude.used, false);  // No amplitude field: geometry only.
}

TEST(Segmentation, ACloudWithoutAPlaneHasNoTableAndNoObjects) {
  cloud::Points points;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int i = 0; i < 20000; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  auto seg = Segment(cloud::FromPoints(points), {});
  ASSERT_TRUE(seg.ok()) << seg.status();
  EXPECT_FALSE(seg->table_found);
  EXPECT_TRUE(seg->objects.empty());
  EXPECT_TRUE(seg->table_indices.empty());
}

TEST(Segmentation, ATableWithoutObjectsHasNoCandidates) {
  const auto scene = MakeScene(0.8f, {});
  auto seg = Segment(scene.cloud, {});
  ASSERT_TRUE(seg.ok()) << seg.status();
  EXPECT_TRUE(seg->table_found);
  EXPECT_TRUE(seg->objects.empty());
  EXPECT_GT(seg->table_indices.size(), 0.95 * scene.cloud.size());
}

TEST(Segmentation, AnUpConstraintRejectsAVerticalPlane) {
  // The same table turned on its side: a wall.
  auto scene = MakeScene(0.8f, {});
  auto points = cloud::ReadPoints(scene.cloud);
  ASSERT_TRUE(points.ok());
  for (auto& p : *points) p = Eigen::Vector3f(p.x(), p.z(), p.y());
  SegmentationOptions o;
  o.up = Eigen::Vector3f::UnitZ();
  auto seg = Segment(cloud::FromPoints(*points), o);
  ASSERT_TRUE(seg.ok()) << seg.status();
  EXPECT_FALSE(seg->table_found);
}

TEST(Segmentation, RejectsBadOptionsNamingTheField) {
  SegmentationOptions o;
  o.plane_distance = 0;
  auto seg = Segment(MakeScene(0.5f, {}).cloud, o);
  ASSERT_FALSE(seg.ok());
  EXPECT_NE(seg.status().message().find("plane_distance"), std::string::npos);
}

}  // namespace
}  // namespace percept::tabletop
