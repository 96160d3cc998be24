#include "core/sim/mesh.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace percept::sim {
namespace {

TEST(MeshTest, BoxHasTwelveTrianglesAndItsSurfaceArea) {
  const Mesh box = MakeBox({1, 2, 3});
  EXPECT_EQ(box.triangles.size(), 12u);
  EXPECT_NEAR(box.Area(), 2 * (1 * 2 + 2 * 3 + 1 * 3), 1e-5);
  EXPECT_TRUE(box.Bounds().isApprox(
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.5, -1, -1.5), Eigen::Vector3d(0.5, 1, 1.5))));
}

TEST(MeshTest, LatheShapesApproachTheirAnalyticAreas) {
  const double pi = std::numbers::pi;
  EXPECT_NEAR(MakeCylinder(0.5, 2, 128).Area(), 2 * pi * 0.5 * 2 + 2 * pi * 0.25, 0.02);
  EXPECT_NEAR(MakeSphere(1, 128).Area(), 4 * pi, 0.01);
  EXPECT_NEAR(MakeTorus(1, 0.2, 128, 64).Area(), 4 * pi * pi * 0.2, 0.01);
  const Eigen::AlignedBox3d cone = MakeCone(0.3, 0, 1).Bounds();
  EXPECT_NEAR(cone.min().z(), 0, 1e-6);
  EXPECT_NEAR(cone.max().z(), 1, 1e-6);
}

TEST(MeshTest, CupIsOpenAtTheTopWithAnInnerWall) {
  const Mesh cup = MakeCup(0.04, 0.1, 0.005, 64);
  const double pi = std::numbers::pi;
  // Outer side + inner side + rim + outer bottom + inner bottom.
  const double expected = 2 * pi * 0.04 * 0.1 + 2 * pi * 0.035 * 0.095 +
                          pi * (0.04 * 0.04 - 0.035 * 0.035) + pi * 0.04 * 0.04 +
                          pi * 0.035 * 0.035;
  EXPECT_NEAR(cup.Area(), expected, expected * 0.01);
}

TEST(MeshTest, AppendPlacesVerticesByPose) {
  Mesh m;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(5, 0, 0);
  m.Append(MakeBox({1, 1, 1}), pose);
  m.Append(MakeBox({1, 1, 1}));
  EXPECT_EQ(m.vertices.size(), 16u);
  EXPECT_NEAR(m.Bounds().max().x(), 5.5, 1e-6);
  EXPECT_EQ(m.triangles.back().maxCoeff(), 15);
}

}  // namespace
}  // namespace percept::sim
