// The world frame of real scans (world_frame.h) and the sparse-scan
// options (MapOptions::sparse_spacing).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/kitchen/semantic_map.h"
#include "core/kitchen/world_frame.h"
#include "tests/core/kitchen/synthetic.h"

namespace percept::kitchen {
namespace {

// A tabletop view in a sensor frame: a 1.2 x 0.8 m table 0.72 m above a
// 2 x 2 m floor patch and a box side standing on the table, all rotated so
// that up is 60 degrees from the frame's +Z, the sensor (origin) above.
cloud::Points SensorFrameTabletop(Eigen::Vector3f* up) {
  std::mt19937 rng(3);
  cloud::Points p;
  testing::AddRectangle({-1, 1, 0}, {2, 0, 0}, {0, 2, 0}, 0.02f, 0.002f, rng, &p);
  testing::AddRectangle({-0.6f, 1.6f, 0.72f}, {1.2f, 0, 0}, {0, 0.8f, 0}, 0.01f, 0.002f, rng, &p);
  testing::AddRectangle({-0.2f, 2, 0.72f}, {0.3f, 0, 0}, {0, 0, 0.3f}, 0.01f, 0.002f, rng, &p);
  const Eigen::Matrix3f r =
      Eigen::AngleAxisf(static_cast<float>(60 * M_PI / 180), Eigen::Vector3f::UnitX())
          .toRotationMatrix();
  for (auto& q : p) q = r * (q - Eigen::Vector3f(0, 0, 1.6f));  // Sensor 1.6 m up.
  *up = r * Eigen::Vector3f::UnitZ();
  return p;
}

TEST(WorldFrame, SensorFrameTabletopGetsTheTableAndFloorNormalAsUp) {
  Eigen::Vector3f up;
  const cloud::Points scan = SensorFrameTabletop(&up);
  auto frame = EstimateWorldFrame(scan);
  ASSERT_TRUE(frame.ok()) << frame.status();
  EXPECT_TRUE(frame->sensor_frame);
  EXPECT_GT(frame->up.dot(up), std::cos(2 * M_PI / 180)) << frame->Describe();
  const cloud::Points world = ToWorldFrame(scan, *frame);
  // The floor at 0, the table 0.72 m above it.
  std::vector<float> z;
  for (const auto& q : world) z.push_back(q.z());
  std::sort(z.begin(), z.end());
  EXPECT_NEAR(z[z.size() / 4], 0, 0.02);
  EXPECT_NEAR(z[z.size() - z.size() / 10], 0.72, 0.03);
}

TEST(WorldFrame, ZUpScanKeepsZAndRemovesASmallTilt) {
  cloud::Points room = testing::BoxRoom({4, 3, 2.5f}, 0.05f, 0.002f, 1);
  const Eigen::Matrix3f tilt =
      Eigen::AngleAxisf(static_cast<float>(3 * M_PI / 180), Eigen::Vector3f::UnitY())
          .toRotationMatrix();
  for (auto& q : room) q = tilt * (q - Eigen::Vector3f(2, 1.5f, 1.2f));
  auto frame = EstimateWorldFrame(room);
  ASSERT_TRUE(frame.ok()) << frame.status();
  EXPECT_FALSE(frame->sensor_frame);
  EXPECT_NEAR(frame->tilt_deg, 3, 0.5);
  EXPECT_GT(frame->up.dot(tilt * Eigen::Vector3f::UnitZ()), std::cos(0.5 * M_PI / 180));
}

TEST(WorldFrame, BadInputIsNamed) {
  EXPECT_EQ(EstimateWorldFrame({}).status().code(), absl::StatusCode::kInvalidArgument);
  WorldFrameOptions bad;
  bad.parallel_deg = 50;
  EXPECT_EQ(EstimateWorldFrame(testing::BoxRoom({2, 2, 2}, 0.05f, 0, 1), bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(PointSpacing, IsTheGridStepAndIgnoresDuplicates) {
  std::mt19937 rng(1);
  cloud::Points p;
  testing::AddRectangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.02f, 0, rng, &p);
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i) p.push_back(p[i]);  // Every point twice.
  EXPECT_NEAR(PointSpacing(p), 0.02, 0.001);
  EXPECT_EQ(PointSpacing({}), 0);
}

TEST(MapOptions, SparseScansScalePlanesAndLeavesAndTurnTheStoppersOff) {
  const MapOptions o;
  double scale = 0;
  const MapOptions dense = ForSpacing(o, 0.004, &scale);
  EXPECT_EQ(scale, 1);
  EXPECT_EQ(dense.planes.point_distance, o.planes.point_distance);
  EXPECT_EQ(dense.regions.stopper_depth, o.regions.stopper_depth);
  const MapOptions sparse = ForSpacing(o, 0.025, &scale);
  EXPECT_DOUBLE_EQ(scale, 2.5);
  EXPECT_DOUBLE_EQ(sparse.planes.point_distance, 2.5 * o.planes.point_distance);
  EXPECT_DOUBLE_EQ(sparse.planes.coarse_cell, 2.5 * o.planes.coarse_cell);
  EXPECT_DOUBLE_EQ(sparse.regions.min_leaf, 2.5 * o.regions.min_leaf);
  EXPECT_EQ(sparse.regions.stopper_depth, 0);
  ForSpacing(o, 1.0, &scale);
  EXPECT_EQ(scale, o.max_sparse_scale);
  MapOptions off = o;
  off.sparse_spacing = 0;
  ForSpacing(off, 1.0, &scale);
  EXPECT_EQ(scale, 1);
}

}  // namespace
}  // namespace percept::kitchen
