#include "core/rgbd/geometric.h"

#include <gtest/gtest.h>

#include "core/eval/confusion.h"
#include "tests/core/rgbd/rgbd_data.h"

namespace percept::rgbd {
namespace {

eval::ConfusionMatrix Score(const std::vector<int32_t>& truth, const std::vector<int32_t>& labels) {
  eval::ConfusionMatrix m({kClassNames.begin(), kClassNames.end()});
  m.Add(truth, labels);
  return m;
}

TEST(Geometric, LabelsSimulatedRooms) {
  for (uint64_t seed : {900001u, 900002u}) {
    auto f = testing::SimRoom(seed);
    ASSERT_TRUE(f.ok()) << f.status();
    auto r = SegmentGeometric(f->frame, {});
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->labels.size(), f->truth.size());
    const auto m = Score(f->truth, r->labels);
    EXPECT_GT(m.OverallAccuracy(), 0.9) << f->source;
    EXPECT_GE(r->walls, 1);
    EXPECT_GE(r->objects, 1);
    EXPECT_NEAR(r->ground_plane[2], 1.0, 1e-9);
    // Pixels without depth carry no label and no segment.
    for (size_t i = 0; i < f->truth.size(); ++i) {
      const bool depth = std::isfinite(f->frame.points.at<cv::Vec3f>(
          static_cast<int>(i / f->frame.width()), static_cast<int>(i % f->frame.width()))[2]);
      if (!depth) {
        EXPECT_EQ(r->labels[i], -1);
        EXPECT_EQ(r->segments[i], -1);
      }
    }
  }
}

TEST(Geometric, EstimatedGroundMatchesTheCalibratedOne) {
  auto f = testing::SimRoom(900003);
  ASSERT_TRUE(f.ok()) << f.status();
  GeometricOptions o;
  o.estimate_ground = true;
  auto r = SegmentGeometric(f->frame, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_GT(r->ground_plane[2], 0.99);
  EXPECT_LT(std::abs(r->ground_plane[3]), 0.02);
}

TEST(Geometric, RejectsBadOptionsAndHonoursCancel) {
  auto f = testing::SimRoom(900004);
  ASSERT_TRUE(f.ok()) << f.status();
  GeometricOptions o;
  o.voxel_size = 0;
  EXPECT_EQ(SegmentGeometric(f->frame, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.ground_plane.setZero();
  EXPECT_EQ(SegmentGeometric(f->frame, o).status().code(), absl::StatusCode::kInvalidArgument);
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_EQ(SegmentGeometric(f->frame, {}, cancel).status().code(), absl::StatusCode::kCancelled);
}

TEST(Geometric, MosdObjectsAreFound) {
  if (!testing::HaveMosd()) GTEST_SKIP() << "PERCEPT_SHARED_DATA/mosd not found";
  GeometricOptions o;
  o.estimate_ground = true;
  o.up = {0, -1, 0};
  eval::ConfusionMatrix all({kClassNames.begin(), kClassNames.end()});
  for (int n : {0, 18, 26, 35}) {
    auto f = testing::Mosd(n);
    ASSERT_TRUE(f.ok()) << f.status();
    auto r = SegmentGeometric(f->frame, o);
    ASSERT_TRUE(r.ok()) << f->source << ": " << r.status();
    all.Merge(Score(f->truth, r->labels));
  }
  EXPECT_GE(all.Scores(kObject).precision, 0.85);
  EXPECT_GE(all.Scores(kObject).recall, 0.85);
}

}  // namespace
}  // namespace percept::rgbd
