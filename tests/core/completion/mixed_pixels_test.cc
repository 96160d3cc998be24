// Mixed pixels (core/completion/mixed_pixels.h) on a synthetic scan: a
// sensor at the origin sees a near panel in front of a far wall; beams
// beside the panel's vertical edges blend the two ranges.
#include "core/completion/mixed_pixels.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

namespace percept::completion {
namespace {

constexpr float kStep = 0.005f;  // Radians between beams.

struct Scan {
  cloud::Points points;
  std::vector<bool> blended;
};

// Beams on a 41 x 41 grid of yaw and pitch about +y; the panel (range 5 m)
// covers yaws in [-0.05, 0.05], the wall behind it is at 8 m. The beam on
// each side of the panel's edges, in every second row, returns a blend of
// its own range and its neighbour's across the edge when `mix` is set. Ranges are exact (no
// noise), on a panel and a wall facing the sensor (ranges vary with the
// beam's angle as on planes).
Scan MakeScan(bool mix) {
  Scan s;
  for (int row = -20; row <= 20; ++row) {
    for (int col = -20; col <= 20; ++col) {
      const float yaw = col * kStep, pitch = row * kStep;
      const Eigen::Vector3f dir =
          Eigen::Vector3f(std::sin(yaw), std::cos(yaw), std::tan(pitch)).normalized();
      const bool panel = std::abs(col) <= 10;
      const float depth = panel ? 5.0f : 8.0f;  // Along +y.
      float range = depth / dir.y();
      const bool edge = std::abs(col) == 10 || std::abs(col) == 11;
      if (mix && edge && row % 2 == 0) {
        const float own = std::abs(col) == 10 ? 0.5f : 0.8f;  // 6.5 m and 7.4 m deep.
        range = own * range + (1 - own) * (panel ? 8.0f : 5.0f) / dir.y();
        s.blended.push_back(true);
      } else {
        s.blended.push_back(false);
      }
      s.points.push_back(range * dir);
    }
  }
  return s;
}

TEST(MixedPixels, FlagsTheBlendedBeamsAndNoSurfacePoint) {
  const Scan scan = MakeScan(true);
  const std::vector<bool> flags = MixedPixels(scan.points, Eigen::Vector3f::Zero(), {}, {});
  int blended = 0, found = 0, false_flags = 0;
  for (size_t i = 0; i < flags.size(); ++i) {
    blended += scan.blended[i];
    found += flags[i] && scan.blended[i];
    false_flags += flags[i] && !scan.blended[i];
  }
  // 21 even rows x 4 edge beams.
  EXPECT_EQ(blended, 84);
  EXPECT_EQ(found, 84);
  EXPECT_EQ(false_flags, 0);
}

TEST(MixedPixels, KeepsADepthEdgeWithoutBlending) {
  const Scan scan = MakeScan(false);
  const std::vector<bool> flags = MixedPixels(scan.points, Eigen::Vector3f::Zero(), {}, {});
  EXPECT_EQ(std::count(flags.begin(), flags.end(), true), 0);
}

TEST(MixedPixels, TestsOnlyTheChosenPointsAndSkipsNonFinite) {
  Scan scan = MakeScan(true);
  std::vector<bool> tested(scan.points.size(), false);
  size_t first_blended = 0;
  while (!scan.blended[first_blended]) ++first_blended;
  tested[first_blended] = true;
  const std::vector<bool> one = MixedPixels(scan.points, Eigen::Vector3f::Zero(), tested, {});
  EXPECT_EQ(std::count(one.begin(), one.end(), true), 1);
  EXPECT_TRUE(one[first_blended]);
  scan.points[first_blended] = Eigen::Vector3f::Constant(NAN);
  const std::vector<bool> none = MixedPixels(scan.points, Eigen::Vector3f::Zero(), tested, {});
  EXPECT_EQ(std::count(none.begin(), none.end(), true), 0);
}

}  // namespace
}  // namespace percept::completion
