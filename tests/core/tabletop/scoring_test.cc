// Flying-pixel detection on a synthetic range image and IoU scoring with
// unscored (sensor-artefact) points.
#include "core/tabletop/scoring.h"

#include <gtest/gtest.h>

#include "core/tabletop/flying_pixels.h"

namespace percept::tabletop {
namespace {

// A 9 x 5 image seen from the origin along +z: a wall at 2 m, a board at 1 m
// over columns 0-2, and columns 3-4 blended between them (0.33 / 0.67).
cloud::Points EdgeImage() {
  cloud::Points points;
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 9; ++x) {
      const float z = x <= 2 ? 1.0f : x == 3 ? 1.33f : x == 4 ? 1.67f : 2.0f;
      points.emplace_back(0.01f * (x - 4) * z, 0.01f * (y - 2) * z, z);
    }
  }
  return points;
}

TEST(FlyingPixels, FlagsTheBlendedChainButNotTheEdgesItJoins) {
  const auto flying = FlyingPixels(EdgeImage(), 9, 5, Eigen::Vector3f::Zero(), 0.03);
  for (int y = 1; y < 4; ++y) {
    for (int x = 1; x < 8; ++x) {
      EXPECT_EQ(flying[y * 9 + x], x == 3 || x == 4) << x << "," << y;
    }
  }
  for (int x = 0; x < 9; ++x) EXPECT_EQ(flying[x], 0);  // Border rows are never flagged.
}

TEST(FlyingPixels, AJumpBelowTheThresholdIsNotFlagged) {
  const auto flying = FlyingPixels(EdgeImage(), 9, 5, Eigen::Vector3f::Zero(), 0.5);
  for (char f : flying) EXPECT_EQ(f, 0);
}

TEST(FlyingPixels, MismatchedSizesFlagNothing) {
  const auto flying = FlyingPixels(EdgeImage(), 9, 4, Eigen::Vector3f::Zero(), 0.03);
  EXPECT_EQ(flying.size(), 45u);
  for (char f : flying) EXPECT_EQ(f, 0);
}

TEST(Scoring, UnscoredPointsCountOnNeitherSideOfTheIoU) {
  // Instance 7 has 4 scored points; the candidate holds 2 of them, 1 table
  // point and 3 unscored points: IoU 2 / (3 + 4 - 2) = 0.4 < 0.5.
  std::vector<int32_t> instance = {7, 7, 7, 7, -1, kUnscored, kUnscored, kUnscored};
  EXPECT_EQ(MatchInstance({0, 1, 4, 5, 6, 7}, instance), -1);
  // Three of its points and the unscored ones: IoU 3 / 4 = 0.75.
  EXPECT_EQ(MatchInstance({0, 1, 2, 5, 6, 7}, instance), 7);
  // Were the unscored points background, the same candidate would fail.
  std::vector<int32_t> background = {7, 7, 7, 7, -1, -1, -1, -1};
  EXPECT_EQ(MatchInstance({0, 1, 2, 5, 6, 7}, background), -1);
}

TEST(Scoring, ArtefactPointsOfASimulatedCloudAreUnscored) {
  const cloud::PointCloud points = cloud::FromPoints(cloud::Points(5, Eigen::Vector3f::Zero()));
  auto with_instance =
      cloud::WithField(points, "instance", cloud::DataType::kInt32, {0, 3, 3, 3, 3});
  ASSERT_TRUE(with_instance.ok());
  EXPECT_EQ(*ScoringInstances(*with_instance), (std::vector<int32_t>{-1, 3, 3, 3, 3}));
  // Mixed pixel, glass displaced, glass surface (kept), specular stray.
  auto with_artifact =
      cloud::WithField(*with_instance, "artifact", cloud::DataType::kUint8, {0, 1, 2, 3, 4});
  ASSERT_TRUE(with_artifact.ok());
  EXPECT_EQ(*ScoringInstances(*with_artifact),
            (std::vector<int32_t>{-1, kUnscored, kUnscored, 3, kUnscored}));
  EXPECT_EQ(ScoringInstances(cloud::FromPoints({})).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::tabletop
