#include "core/sim/kinect.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "core/sim/scene_builder.h"
#include "tests/core/sim/sim_test_util.h"

namespace percept::sim {
namespace {

using testing::AddBox;
using testing::AddWall;
using testing::Caster;
using testing::Matte;

SensorOutput Capture(const Scene& scene, const KinectOptions& o) {
  auto caster = Caster(scene);
  auto out = CaptureKinect(*caster, internal::LookAt({0, 0, 0}, {1, 0, 0}), o);
  EXPECT_TRUE(out.ok()) << out.status();
  return std::move(*out);
}

int CountArtifact(const SensorOutput& out, Artifact a) {
  int n = 0;
  for (int32_t v : testing::Ints(out.cloud, "artifact")) n += v == static_cast<int32_t>(a);
  return n;
}

TEST(KinectTest, DepthSigmaGrowsWithTheSquareOfDepth) {
  KinectOptions o;
  o.disparity_subpixel = 0;
  for (double z : {1.0, 2.0, 3.5}) {
    Scene scene;
    AddWall(&scene, z, Matte(0.5f));
    std::vector<double> errors;
    for (const Eigen::Vector3f& p : testing::Xyz(Capture(scene, o).cloud)) {
      if (p.allFinite()) errors.push_back(p.x() - z);
    }
    ASSERT_GT(errors.size(), 300000u);
    EXPECT_NEAR(testing::StdDev(errors), o.sigma_coefficient * z * z,
                0.04 * o.sigma_coefficient * z * z)
        << z;
  }
}

TEST(KinectTest, DepthIsQuantizedToSubpixelDisparities) {
  Scene scene;
  AddWall(&scene, 3, Matte(0.5f));
  KinectOptions o;
  const SensorOutput out = Capture(scene, o);
  const double fb = out.cameras[0].fx * o.baseline;
  std::set<float> depths;
  for (const Eigen::Vector3f& p : testing::Xyz(out.cloud)) {
    if (!p.allFinite()) continue;
    depths.insert(p.x());
    const double steps = fb / p.x() * o.disparity_subpixel;
    ASSERT_NEAR(steps, std::round(steps), 1e-3);
  }
  EXPECT_LT(depths.size(), 20u);  // sigma 1.3 cm at 3 m vs 2.9 cm steps.
  EXPECT_GT(depths.size(), 2u);
}

TEST(KinectTest, HolesOnGlassDarkSurfacesAndProjectorShadows) {
  Scene scene;
  AddWall(&scene, 3, Matte(0.5f));
  AddBox(&scene, {1.5, 0, 0}, {0.05, 0.4, 0.4}, Matte(0.5f), 2);
  KinectOptions o;
  const SensorOutput out = Capture(scene, o);
  // The projector 7.5 cm to the right shadows a strip of about
  // 0.075 * (3 - 1.5) / 1.5 m on the wall beside the box: ~ 0.4 m tall.
  EXPECT_GT(CountArtifact(out, Artifact::kShadowHole), 500);
  o.shadows = false;
  EXPECT_EQ(CountArtifact(Capture(scene, o), Artifact::kShadowHole), 0);

  Scene glass_scene;
  AddWall(&glass_scene, 3, Matte(0.02f));
  Material glass = Matte(0.5f);
  glass.transparent = true;
  AddBox(&glass_scene, {1.5, 0, 0}, {0.01, 0.4, 0.4}, glass, 3);
  const SensorOutput holes = Capture(glass_scene, KinectOptions{});
  EXPECT_GT(CountArtifact(holes, Artifact::kTransparentHole), 10000);
  EXPECT_GT(CountArtifact(holes, Artifact::kDarkHole), 200000);
  for (const Eigen::Vector3f& p : testing::Xyz(holes.cloud)) ASSERT_FALSE(p.allFinite());
  for (int32_t l : testing::Ints(holes.cloud, "label")) ASSERT_EQ(l, 0);
}

TEST(KinectTest, FrameHasDepthAndColourImages) {
  Scene scene;
  AddWall(&scene, 2, Matte(0.5f));
  const SensorOutput out = Capture(scene, KinectOptions{});
  EXPECT_EQ(out.cloud.width, 640u);
  EXPECT_EQ(out.cloud.height, 480u);
  EXPECT_NEAR(out.cameras[0].fx, 525, 1.5);
  ASSERT_EQ(out.images.size(), 2u);
  EXPECT_EQ(out.images[0].image.type(), CV_16UC1);
  EXPECT_EQ(out.images[1].image.type(), CV_8UC3);
  EXPECT_NEAR(out.images[0].image.at<uint16_t>(240, 320), 2000, 40);
}

TEST(KinectTest, BadOptionsAreRejectedNamingTheField) {
  KinectOptions o;
  o.min_range = 0;
  EXPECT_NE(o.Validate().message().find("min_range"), std::string::npos);
  o = {};
  o.max_range = 0.4;
  EXPECT_NE(o.Validate().message().find("kinect option max_range"), std::string::npos);
  o = {};
  o.disparity_subpixel = -1;
  EXPECT_NE(o.Validate().message().find("disparity_subpixel"), std::string::npos);
  o = {};
  o.specular_hole_probability = 2;
  EXPECT_NE(o.Validate().message().find("specular_hole_probability"), std::string::npos);
}

}  // namespace
}  // namespace percept::sim
