#include "core/sim/tof.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/sim/scene_builder.h"
#include "tests/core/sim/sim_test_util.h"

namespace percept::sim {
namespace {

using testing::AddBox;
using testing::AddWall;
using testing::Caster;
using testing::Matte;

constexpr int32_t kArtifactMixed = static_cast<int32_t>(Artifact::kMixedPixel);

TofOptions Quiet() {
  TofOptions o;
  o.flying_pixel_probability = 0;
  o.amplitude_noise = 0;
  o.registered_cameras = false;
  return o;
}

SensorOutput Capture(const Scene& scene, const Eigen::Isometry3d& pose, const TofOptions& o) {
  auto caster = Caster(scene);
  auto out = CaptureTof(*caster, pose, o);
  EXPECT_TRUE(out.ok()) << out.status();
  return std::move(*out);
}

Eigen::Isometry3d FacingX() { return internal::LookAt({0, 0, 0}, {1, 0, 0}); }

// Range errors divided by the sigma the options predict from each pixel's amplitude.
std::vector<double> NormalizedErrors(const SensorOutput& out, double wall, const TofOptions& o,
                                     double* mean_amplitude_ratio, float reflectance) {
  const cloud::Points p = testing::Xyz(out.cloud);
  const std::vector<double> amplitude = testing::Floats(out.cloud, "amplitude");
  std::vector<double> normalized, ratio;
  for (size_t i = 0; i < p.size(); ++i) {
    if (!p[i].allFinite()) continue;
    const Eigen::Vector3d d = p[i].cast<double>().normalized();
    const double range = wall / d.x();
    const double model = o.amplitude_at_1m * reflectance * d.x() / (range * range);
    ratio.push_back(amplitude[i] / model);
    const double sigma = o.sigma_reference * o.reference_amplitude / model;
    normalized.push_back((p[i].norm() - range) / sigma);
  }
  *mean_amplitude_ratio = testing::Mean(ratio);
  return normalized;
}

TEST(TofTest, IsAnSr4000FrameWithAmplitudeAndConfidence) {
  Scene scene;
  AddWall(&scene, 2, Matte(0.5f));
  const SensorOutput out = Capture(scene, FacingX(), TofOptions{});
  EXPECT_EQ(out.cloud.width, 176u);
  EXPECT_EQ(out.cloud.height, 144u);
  for (const char* f :
       {"amplitude", "confidence", "rgba", "temperature", "label", "instance", "artifact"}) {
    EXPECT_TRUE(out.cloud.HasField(f)) << f;
  }
  ASSERT_EQ(out.cameras.size(), 3u);
  EXPECT_EQ(out.cameras[0].name, "tof");
  EXPECT_NEAR(2 * std::atan(88.0 / out.cameras[0].fx) * 180 / M_PI, 43.6, 0.01);
  EXPECT_NEAR((out.cameras[1].pose.translation() - out.pose.translation()).norm(), 0.06, 1e-9);
  std::vector<std::string> names;
  for (const NamedImage& image : out.images) names.push_back(image.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"depth", "amplitude", "confidence", "rgb", "thermal"}));
  EXPECT_EQ(out.images[0].image.type(), CV_16UC1);
  EXPECT_NEAR(out.images[0].image.at<uint16_t>(72, 88), 2000, 30);
}

TEST(TofTest, RangeNoiseGrowsAsAmplitudeFallsAsDocumented) {
  const TofOptions o = Quiet();
  for (const auto& [distance, reflectance] : {std::pair{1.0, 0.8f}, std::pair{3.0, 0.2f}}) {
    Scene scene;
    AddWall(&scene, distance, Matte(reflectance));
    double amplitude_ratio = 0;
    const std::vector<double> e =
        NormalizedErrors(Capture(scene, FacingX(), o), distance, o, &amplitude_ratio, reflectance);
    ASSERT_GT(e.size(), 20000u);
    EXPECT_NEAR(testing::StdDev(e), 1.0, 0.05) << distance;
    EXPECT_NEAR(testing::Mean(e), 0.0, 0.03) << distance;
    EXPECT_NEAR(amplitude_ratio, 1.0, 0.01) << distance;
  }
}

TEST(TofTest, GlassReturnsPointsDisplacedBelowTheTable) {
  Scene scene;
  scene.AddMesh(MakePlane({4, 4}), Eigen::Isometry3d::Identity(), Surface{Matte(0.5f), 1, 0});
  Material glass = Matte(0.08f);
  glass.transparent = true;
  scene.AddMesh(MakeCup(0.05, 0.15, 0.003, 48), Eigen::Isometry3d::Identity(),
                Surface{glass, 12, 5});
  const Eigen::Isometry3d pose = internal::LookAt({-0.5, 0, 0.6}, {0, 0, 0.05});
  TofOptions o = Quiet();
  o.glass_displaced_probability = 0;
  o.glass_surface_probability = 1;
  int first_on_glass = 0;
  for (int32_t l : testing::Ints(Capture(scene, pose, o).cloud, "label")) first_on_glass += l == 12;
  o = Quiet();
  const SensorOutput out = Capture(scene, pose, o);
  const std::vector<int32_t> artifact = testing::Ints(out.cloud, "artifact");
  const cloud::Points p = testing::Xyz(out.cloud);
  int displaced = 0, below = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (artifact[i] != static_cast<int32_t>(Artifact::kGlassDisplaced)) continue;
    ++displaced;
    below += p[i].z() < 0;
  }
  ASSERT_GT(first_on_glass, 500);
  EXPECT_NEAR(static_cast<double>(displaced) / first_on_glass, o.glass_displaced_probability, 0.06);
  EXPECT_GT(below, 0.9 * displaced);
}

TEST(TofTest, FlyingPixelsAtOccludingEdgesOnlyWhenEnabled) {
  Scene scene;
  AddWall(&scene, 3, Matte(0.5f));
  AddBox(&scene, {1.5, 0, 0}, {0.05, 0.5, 0.5}, Matte(0.5f), 2);
  TofOptions o = Quiet();
  const auto flying = [&] {
    int n = 0;
    for (int32_t a : testing::Ints(Capture(scene, FacingX(), o).cloud, "artifact"))
      n += a == kArtifactMixed;
    return n;
  };
  EXPECT_EQ(flying(), 0);
  o.flying_pixel_probability = 0.6;
  // The square's outline is about 4 * 0.5 m / 1.5 m * 199 px/rad, two pixels per edge crossing.
  EXPECT_GT(flying(), 200);
}

TEST(TofTest, SpecularMetalHasLowConfidenceAndStrayRanges) {
  Scene scene;
  Material metal = Matte(0.5f);
  metal.specular = true;
  AddWall(&scene, 1.5, metal);
  const TofOptions o = Quiet();
  const SensorOutput out = Capture(scene, FacingX(), o);
  const std::vector<double> confidence = testing::Floats(out.cloud, "confidence");
  const std::vector<int32_t> artifact = testing::Ints(out.cloud, "artifact");
  int strays = 0, valid = 0;
  for (size_t i = 0; i < confidence.size(); ++i) {
    if (std::isnan(confidence[i])) continue;
    ++valid;
    EXPECT_LE(confidence[i], o.specular_confidence_factor);
    strays += artifact[i] == static_cast<int32_t>(Artifact::kSpecularStray);
  }
  EXPECT_NEAR(static_cast<double>(strays) / valid, o.specular_stray_probability, 0.02);
}

TEST(TofTest, RegisteredCamerasColourAndWarmThePoints) {
  Scene scene;
  Material hot = Matte(0.5f);
  hot.temperature = 60;
  hot.color = {1, 0, 0};
  AddWall(&scene, 1.5, hot);
  const SensorOutput out = Capture(scene, FacingX(), TofOptions{});
  const std::vector<double> t = testing::Floats(out.cloud, "temperature");
  const std::vector<int32_t> rgba = testing::Ints(out.cloud, "rgba");
  std::vector<double> warm;
  for (size_t i = 0; i < t.size(); ++i) {
    if (!std::isnan(t[i])) warm.push_back(t[i]);
  }
  ASSERT_GT(warm.size(), 10000u);
  EXPECT_NEAR(testing::Mean(warm), 60, 0.1);
  const uint32_t c = static_cast<uint32_t>(rgba[72 * 176 + 88]);
  EXPECT_GT((c >> 16) & 0xFF, 150u);
  EXPECT_LT(c & 0xFF, 30u);
}

TEST(TofTest, BadOptionsAreRejectedNamingTheField) {
  TofOptions o;
  o.glass_displaced_probability = 0.7;
  o.glass_surface_probability = 0.5;
  EXPECT_NE(o.Validate().message().find("glass_displaced_probability"), std::string::npos);
  o = {};
  o.width = 1;
  EXPECT_TRUE(absl::IsInvalidArgument(o.Validate()));
  o = {};
  o.rgb.hfov_deg = 200;
  EXPECT_NE(o.Validate().message().find("rgb"), std::string::npos);
  o = {};
  EXPECT_TRUE(SetParam(o.Params(), "thermal_offset_x", "0.1").ok());
  EXPECT_DOUBLE_EQ(o.thermal.offset.x(), 0.1);
  EXPECT_TRUE(o.Validate().ok());
}

}  // namespace
}  // namespace percept::sim
