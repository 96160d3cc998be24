// Linear-interpolation hole filling (the section-4 baseline): a hole inside a
// tilted plane is bridged on the plane, a missing corner is not extrapolated.
#include "core/completion/hole_filling.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/eval/surface_distance.h"

namespace percept::completion {
namespace {

const float kCos = std::cos(0.5236f), kSin = std::sin(0.5236f);

// A 1 x 1 m plane tilted 30 degrees about x, sampled every 2 cm, without the
// points for which `cut` is true.
template <typename Cut>
cloud::Points TiltedPlane(Cut cut) {
  cloud::Points points;
  for (int i = 0; i <= 50; ++i) {
    for (int j = 0; j <= 50; ++j) {
      const float u = 0.02f * i, v = 0.02f * j;
      if (!cut(u, v)) points.emplace_back(u + 3, v * kCos, v * kSin + 1);
    }
  }
  return points;
}

// Plane coordinates (u, v) and the distance from the plane of a point.
Eigen::Vector3f OnPlane(const Eigen::Vector3f& p) {
  const Eigen::Vector3f q = p - Eigen::Vector3f(3, 0, 1);
  return {q.x(), q.y() * kCos + q.z() * kSin, -q.y() * kSin + q.z() * kCos};
}

bool InHole(float u, float v) { return u > 0.3f && u < 0.7f && v > 0.3f && v < 0.7f; }

TEST(HoleFilling, BridgesAHoleOnThePlane) {
  const cloud::Points seen = TiltedPlane(InHole);
  const cloud::Points hole = TiltedPlane([](float u, float v) { return !InHole(u, v); });
  const cloud::Points filled = FillHolesLinearly(seen, 0.04);  // Cells of twice the spacing.
  ASSERT_GT(filled.size(), seen.size());
  EXPECT_GE(eval::ShareWithin(hole, filled, 0.03), 0.99);  // The hole is covered,
  int inside = 0;
  for (size_t i = seen.size(); i < filled.size(); ++i) {
    const Eigen::Vector3f q = OnPlane(filled[i]);
    EXPECT_LT(std::abs(q.z()), 0.005);  // on the plane,
    inside += q.x() > 0.26f && q.x() < 0.74f && q.y() > 0.26f && q.y() < 0.74f;
  }
  EXPECT_GE(inside, 0.9 * (filled.size() - seen.size()));  // by points in the hole.
  EXPECT_EQ(eval::ShareWithin(seen, filled, 1e-6), 1.0);   // The seen points are kept.
}

TEST(HoleFilling, StaysInsideTheHullOfWhatWasSeen) {
  // An L: the corner beyond u, v > 0.6 is missing. Lines between seen cells
  // may cross the notch, never the far corner beyond the hull's edge
  // u + v = 1.6.
  const cloud::Points seen = TiltedPlane([](float u, float v) { return u > 0.6f && v > 0.6f; });
  const cloud::Points filled = FillHolesLinearly(seen, 0.04);
  for (size_t i = seen.size(); i < filled.size(); ++i) {
    const Eigen::Vector3f q = OnPlane(filled[i]);
    EXPECT_LE(q.x() + q.y(), 1.6 + 0.03);
  }
  const cloud::Points corner =
      TiltedPlane([](float u, float v) { return !(u > 0.85f && v > 0.85f); });
  EXPECT_EQ(eval::ShareWithin(corner, filled, 0.015), 0.0);
}

TEST(HoleFilling, TooFewPointsOrABadCellReturnTheInput) {
  const cloud::Points two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(FillHolesLinearly(two, 0.1), two);
  const cloud::Points seen = TiltedPlane(InHole);
  EXPECT_EQ(FillHolesLinearly(seen, 0).size(), seen.size());
  EXPECT_EQ(FillHolesLinearly(seen, -1).size(), seen.size());
}

}  // namespace
}  // namespace percept::completion
