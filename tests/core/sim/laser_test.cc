#include "core/sim/laser.h"

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "tests/core/sim/sim_test_util.h"

namespace percept::sim {
namespace {

using testing::AddBox;
using testing::AddWall;
using testing::Caster;
using testing::Matte;

LaserOptions Narrow() {
  LaserOptions o;
  o.fov_deg = 30;
  o.pitch_min_deg = -15;
  o.pitch_max_deg = 15;
  o.angular_step_deg = 0.25;
  o.pitch_step_deg = 0.25;
  return o;
}

SensorOutput Scan(const Scene& scene, const LaserOptions& o) {
  auto caster = Caster(scene);
  auto out = ScanLaser(*caster, Eigen::Isometry3d::Identity(), o);
  EXPECT_TRUE(out.ok()) << out.status();
  return std::move(*out);
}

int Count(const std::vector<int32_t>& values, int32_t v) {
  return static_cast<int>(std::count(values.begin(), values.end(), v));
}

TEST(LaserTest, RangeNoiseHasTheConfiguredSigmaAndNoBias) {
  Scene scene;
  AddWall(&scene, 5, Matte(0.5f));
  LaserOptions o = Narrow();
  o.mixed_pixel_probability = 0;
  const SensorOutput out = Scan(scene, o);
  std::vector<double> errors;
  for (const Eigen::Vector3f& p : testing::Xyz(out.cloud)) {
    if (!p.allFinite()) continue;
    errors.push_back(p.norm() - 5.0 * p.norm() / p.x());
  }
  ASSERT_GT(errors.size(), 10000u);
  EXPECT_NEAR(testing::StdDev(errors), o.range_sigma, 0.05 * o.range_sigma);
  EXPECT_NEAR(testing::Mean(errors), 0, 3e-4);
}

TEST(LaserTest, OrganizedAsScanLinesByBeamsOrUnorganizedWithoutGaps) {
  Scene scene;
  AddBox(&scene, {5, 0, 0}, {0.1, 2, 2}, Matte(0.5f), 1);
  LaserOptions o = Narrow();
  const SensorOutput organized = Scan(scene, o);
  EXPECT_EQ(organized.cloud.width, 121u);
  EXPECT_EQ(organized.cloud.height, 121u);
  EXPECT_EQ(organized.rays, 121u * 121u);
  o.organized = false;
  const SensorOutput flat = Scan(scene, o);
  EXPECT_EQ(flat.cloud.height, 1u);
  EXPECT_LT(flat.cloud.size(), organized.cloud.size());
  for (const Eigen::Vector3f& p : testing::Xyz(flat.cloud)) ASSERT_TRUE(p.allFinite());
  for (const char* f : {"reflectance", "label", "instance", "artifact"}) {
    EXPECT_TRUE(flat.cloud.HasField(f)) << f;
  }
}

TEST(LaserTest, ReflectanceFollowsTheSurfaceAndRangeDependsOnIt) {
  Scene bright, dark;
  AddWall(&bright, 5, Matte(0.6f));
  AddWall(&dark, 20, Matte(0.01f));
  const SensorOutput b = Scan(bright, Narrow());
  const std::vector<double> r = testing::Floats(b.cloud, "reflectance");
  const cloud::Points p = testing::Xyz(b.cloud);
  std::vector<double> ratio;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].allFinite()) ratio.push_back(r[i] / (0.6 * p[i].x() / p[i].norm()));
  }
  EXPECT_NEAR(testing::Mean(ratio), 1.0, 0.01);
  // 1 % reflectance reaches 30 m * sqrt(0.1) = 9.5 m: nothing at 20 m.
  LaserOptions flat = Narrow();
  flat.organized = false;
  EXPECT_EQ(Scan(dark, flat).cloud.size(), 0u);
}

TEST(LaserTest, MixedPixelsAppearAtDepthEdgesWithTheConfiguredShare) {
  Scene scene;
  AddWall(&scene, 5, Matte(0.5f));
  AddBox(&scene, {3, 0, 0}, {0.1, 0.8, 0.8}, Matte(0.5f), 2);
  LaserOptions o = Narrow();
  o.mixed_pixel_probability = 0;
  const cloud::Points ideal = testing::Xyz(Scan(scene, o).cloud);
  int edges = 0;
  for (size_t i = 0; i + 1 < ideal.size(); ++i) {
    const bool same_line = (i + 1) % 121 != 0;
    const bool edge = same_line && std::abs(ideal[i].norm() - ideal[i + 1].norm()) > 0.5;
    const bool edge_back = i % 121 != 0 && std::abs(ideal[i].norm() - ideal[i - 1].norm()) > 0.5;
    edges += edge || edge_back;
  }
  o.mixed_pixel_probability = 0.5;
  const SensorOutput out = Scan(scene, o);
  const std::vector<int32_t> artifact = testing::Ints(out.cloud, "artifact");
  const cloud::Points p = testing::Xyz(out.cloud);
  const int mixed = Count(artifact, static_cast<int32_t>(Artifact::kMixedPixel));
  ASSERT_GT(edges, 100);
  EXPECT_NEAR(static_cast<double>(mixed) / edges, 0.5, 0.12);
  for (size_t i = 0; i < p.size(); ++i) {
    if (artifact[i] == static_cast<int32_t>(Artifact::kMixedPixel)) {
      EXPECT_GT(p[i].x(), 2.9f);
      EXPECT_LT(p[i].x(), 5.1f);
    }
  }
}

TEST(LaserTest, GlassReturnsWithItsProbabilityAndOtherwiseLetsTheBeamThrough) {
  Scene scene;
  AddWall(&scene, 5, Matte(0.5f), 1);
  Material glass = Matte(0.5f);
  glass.transparent = true;
  AddBox(&scene, {3, 0, 0}, {0.001, 10, 10}, glass, 2);
  LaserOptions o = Narrow();
  o.mixed_pixel_probability = 0;
  const SensorOutput out = Scan(scene, o);
  const std::vector<int32_t> labels = testing::Ints(out.cloud, "label");
  const int on_glass = Count(labels, 2), on_wall = Count(labels, 1);
  // One outcome per beam, whatever the number of faces it crosses.
  EXPECT_NEAR(static_cast<double>(on_glass) / (on_glass + on_wall), o.glass_return_probability,
              0.02);
}

TEST(LaserTest, SameSeedSameScanOtherSeedOtherNoise) {
  Scene scene;
  AddWall(&scene, 5, Matte(0.5f));
  LaserOptions o = Narrow();
  const SensorOutput a = Scan(scene, o), b = Scan(scene, o);
  EXPECT_EQ(a.cloud.data, b.cloud.data);
  o.threads = 1;
  EXPECT_EQ(Scan(scene, o).cloud.data, a.cloud.data);
  o.seed = 2;
  EXPECT_NE(Scan(scene, o).cloud.data, a.cloud.data);
}

TEST(LaserTest, BadOptionsAreRejectedNamingTheField) {
  const auto expect_bad = [](LaserOptions o, const char* field) {
    const absl::Status s = o.Validate();
    EXPECT_TRUE(absl::IsInvalidArgument(s)) << field;
    EXPECT_NE(s.message().find(field), std::string::npos) << s;
  };
  LaserOptions o;
  o.fov_deg = 0;
  expect_bad(o, "fov_deg");
  o = {};
  o.angular_step_deg = -1;
  expect_bad(o, "angular_step_deg");
  o = {};
  o.pitch_min_deg = 40;
  expect_bad(o, "pitch_min_deg");
  o = {};
  o.range_sigma = -0.1;
  expect_bad(o, "range_sigma");
  o = {};
  o.mixed_pixel_probability = 1.5;
  expect_bad(o, "mixed_pixel_probability");
  o = {};
  o.max_range = 0.05;
  expect_bad(o, "max_range");
  o = {};
  o.angular_step_deg = 0.0001;
  o.pitch_step_deg = 0.0001;
  expect_bad(o, "beams");
  EXPECT_TRUE(LaserOptions{}.Validate().ok());
}

TEST(LaserTest, ParamsSetFieldsByName) {
  LaserOptions o;
  EXPECT_TRUE(SetParam(o.Params(), "range_sigma", "0.02").ok());
  EXPECT_TRUE(SetParam(o.Params(), "organized", "false").ok());
  EXPECT_DOUBLE_EQ(o.range_sigma, 0.02);
  EXPECT_FALSE(o.organized);
  EXPECT_TRUE(absl::IsInvalidArgument(SetParam(o.Params(), "range_sigma", "abc")));
  EXPECT_TRUE(absl::IsNotFound(SetParam(o.Params(), "nope", "1")));
}

}  // namespace
}  // namespace percept::sim
