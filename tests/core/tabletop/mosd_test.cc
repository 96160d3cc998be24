// Issue 6's acceptance on the real mOSD Kinect clouds (geometry and Kinect
// colour only: no amplitude, confidence or thermal data).
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "tests/core/tabletop/mosd_eval.h"

namespace percept::tabletop {
namespace {

TEST(Mosd, SegmentationFindsObjectsWithPrecisionAndRecallAboveNinetyPercent) {
  if (testing::MosdDir().empty()) GTEST_SKIP() << "PERCEPT_SHARED_DATA is not set";
  auto r = testing::MosdSegmentation();
  ASSERT_TRUE(r.ok()) << r.status();
  for (const auto& [n, s] : r->files) {
    std::printf("learn%-3d candidates %d objects %d matched %d\n", n, s.candidates, s.objects,
                s.matched);
  }
  std::printf("mOSD objects: precision %.3f recall %.3f; parts: precision %.3f recall %.3f\n",
              r->objects.precision(), r->objects.recall(), r->parts.precision(), r->parts.recall());
  EXPECT_GE(r->objects.precision(), 0.90);
  EXPECT_GE(r->objects.recall(), 0.90);
}

TEST(Mosd, BoxesAgainstCylindersAboveNinetyPercentOnHeldOutFiles) {
  if (testing::MosdDir().empty()) GTEST_SKIP() << "PERCEPT_SHARED_DATA is not set";
  auto r = testing::MosdBoxesVsCylinders();
  ASSERT_TRUE(r.ok()) << r.status();
  std::printf("mOSD boxes vs cylinders: %d of %d matched test objects correct (%.3f)\n", r->correct,
              r->scored, r->accuracy());
  EXPECT_GE(r->scored, 15);
  EXPECT_GE(r->accuracy(), 0.90);
}

TEST(MugScene, FindsTheTableAndTheMug) {
  if (testing::MosdDir().empty()) GTEST_SKIP() << "PERCEPT_SHARED_DATA is not set";
  const std::string path = std::string(std::getenv("PERCEPT_SHARED_DATA")) +
                           "/tabletop/table_scene_mug_stereo_textured.pcd";
  auto cloud = cloud::ReadCloud(path);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  auto seg = Segment(*cloud, {});
  ASSERT_TRUE(seg.ok()) << seg.status();
  ASSERT_TRUE(seg->table_found);
  EXPECT_GT(seg->table_indices.size(), 50000u);
  auto features = ComputeFeatures(*cloud, *seg, {}, {});
  ASSERT_TRUE(features.ok()) << features.status();
  // The mug: an object 5-15 cm tall with a footprint under 150 cm^2.
  int mugs = 0;
  for (const auto& f : *features) {
    const auto& a = f.attributes;
    std::printf("object: max height %.3f m, base area %.4f m^2, %zu ellipses\n", a.at("max_height"),
                a.at("base_area"), f.ellipses.size());
    mugs += a.at("max_height") > 0.05 && a.at("max_height") < 0.15 && a.at("base_area") < 0.015;
  }
  EXPECT_EQ(mugs, 1);
}

}  // namespace
}  // namespace percept::tabletop
