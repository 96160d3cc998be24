// Free space of a synthetic scan (core/completion/free_space.h): a sensor
// at the origin sees a near panel in front of a far wall.
#include "core/completion/free_space.h"

#include <cmath>

#include <gtest/gtest.h>

namespace percept::completion {
namespace {

constexpr float kStep = 0.005f;  // Radians between beams.

// Beams on a 41 x 41 grid of yaw and pitch about +y; the panel (5 m deep
// along +y) covers yaws in [-0.05, 0.05], the wall behind it is 8 m deep.
cloud::Points PanelScan() {
  cloud::Points points;
  for (int row = -20; row <= 20; ++row) {
    for (int col = -20; col <= 20; ++col) {
      const Eigen::Vector3f dir =
          Eigen::Vector3f(std::sin(col * kStep), std::cos(col * kStep), std::tan(row * kStep))
              .normalized();
      const float depth = std::abs(col) <= 10 ? 5.0f : 8.0f;
      points.push_back(depth / dir.y() * dir);
    }
  }
  return points;
}

// The place at `depth` metres along +y in the direction of yaw `yaw`.
Eigen::Vector3f At(float yaw, float depth) {
  return Eigen::Vector3f(std::tan(yaw) * depth, depth, 0.0f);
}

TEST(FreeSpace, TellsSurfacesFreeSpaceAndUnseenPlaces) {
  const FreeSpace space(PanelScan(), Eigen::Vector3f::Zero(), {});
  EXPECT_EQ(space.At(At(0.0f, 5.0f)), Evidence::kSurface);
  EXPECT_EQ(space.At(At(0.0f, 5.04f)), Evidence::kSurface);
  EXPECT_EQ(space.At(At(0.08f, 6.5f)), Evidence::kThrough);  // Beside the panel.
  EXPECT_EQ(space.At(At(0.0f, 4.0f)), Evidence::kThrough);   // In front of it.
  EXPECT_EQ(space.At(At(0.0f, 6.5f)), Evidence::kNone);      // Behind it.
  EXPECT_EQ(space.At(At(0.08f, 8.5f)), Evidence::kNone);     // Behind the wall.
  EXPECT_EQ(space.At(At(0.5f, 6.0f)), Evidence::kNone);      // Outside the scan.
  EXPECT_EQ(space.At(Eigen::Vector3f::Constant(NAN)), Evidence::kNone);
}

// A two-point prototype of a panel kind seen twice: its surface point and
// a point 1 m in front of it. Placed at the panel (and at an unseen place),
// the surface point is seen there, the point in front is seen through.
TEST(PrototypeInFreeSpace, FlagsWhatTheOtherMembersSawThrough) {
  const FreeSpace space(PanelScan(), Eigen::Vector3f::Zero(), {});
  const cloud::Points prototype = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0, -1, 0)};
  const Eigen::Isometry3f panel(Eigen::Translation3f(0, 5, 0));
  const Eigen::Isometry3f unseen(Eigen::Translation3f(0, 20, 30));
  const std::vector<bool> free =
      PrototypeInFreeSpace(space, prototype, {0, 0}, {unseen, panel, unseen});
  EXPECT_EQ(free, std::vector<bool>({false, true}));
  // A point is not tested at the member it came from.
  EXPECT_EQ(PrototypeInFreeSpace(space, prototype, {1, 1}, {unseen, panel}),
            std::vector<bool>({false, false}));
}

}  // namespace
}  // namespace percept::completion
