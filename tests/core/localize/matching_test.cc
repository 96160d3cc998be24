#include <cmath>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "core/localize/icp.h"
#include "core/localize/match_quality.h"
#include "core/localize/neural_gas.h"

namespace percept::localize {
namespace {

// Points on the faces of an L-shaped object (a seat and a back), 1 x 0.6 x 0.9 m.
cloud::Points ChairLike(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  cloud::Points p;
  for (int i = 0; i < n; ++i) {
    if (i % 2)
      p.emplace_back(u(rng) * 0.6f, u(rng) * 0.6f, 0.45f);
    else
      p.emplace_back(0.f, u(rng) * 0.6f, 0.45f + u(rng) * 0.45f);
    if (i % 7 == 0) p.back() = {u(rng) * 0.6f, 0.f, u(rng) * 0.45f};  // A side panel.
  }
  return p;
}

// A pose turned by yaw about z (radians) at translation t.
Eigen::Isometry3d YawPose(double yaw, const Eigen::Vector3d& t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = t;
  pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

cloud::Points Transformed(const cloud::Points& points, const Eigen::Isometry3d& pose) {
  cloud::Points out;
  for (const auto& p : points) out.push_back((pose * p.cast<double>()).cast<float>());
  return out;
}

// Translation (metres) and rotation (radians) between a pose and the truth.
std::pair<double, double> PoseError(const Eigen::Isometry3d& truth, const Eigen::Isometry3d& pose) {
  const Eigen::Isometry3d error = truth.inverse() * pose;
  return {error.translation().norm(), Eigen::AngleAxisd(error.linear()).angle()};
}

TEST(LocalizeIcpTest, RecoversAKnownRigidTransform) {
  const cloud::Points model = ChairLike(3000, 1);
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = (Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
  truth.translation() = Eigen::Vector3d(2.0, -1.0, 0.1);
  IcpOptions o;
  o.min_distance = 0.02;
  auto r = Icp(model, Transformed(ChairLike(3000, 2), truth), YawPose(0.1, {1.9, -0.93, 0.0}), o);
  ASSERT_TRUE(r.ok()) << r.status();
  const auto [metres, radians] = PoseError(truth, r->pose);
  EXPECT_LT(metres, 0.005);
  EXPECT_LT(radians, 0.2 * M_PI / 180);
  EXPECT_GT(r->fitness, 0.9);
}

TEST(LocalizeIcpTest, RecoversTheTransformOfAnExactCopyToAMillimetre) {
  const cloud::Points model = ChairLike(3000, 5);
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = (Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(0.04, Eigen::Vector3d::UnitY()))
                       .toRotationMatrix();
  truth.translation() = Eigen::Vector3d(-1.0, 0.5, 0.02);
  IcpOptions o;
  o.min_distance = 0.01;
  o.iterations = 100;
  auto r = Icp(model, Transformed(model, truth), YawPose(-0.2, {-0.94, 0.44, 0.0}), o);
  ASSERT_TRUE(r.ok()) << r.status();
  const auto [metres, radians] = PoseError(truth, r->pose);
  EXPECT_LT(metres, 0.001);
  EXPECT_LT(radians, 0.1 * M_PI / 180);
  EXPECT_GT(r->fitness, 0.99);
}

TEST(LocalizeIcpTest, UprightModeKeepsTheModelLevel) {
  const cloud::Points model = ChairLike(2000, 3);
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(0.3, 0.2, 0.0);
  cloud::Points data;
  for (const auto& m : ChairLike(2000, 4)) data.push_back((truth * m.cast<double>()).cast<float>());
  IcpOptions o;
  o.upright = true;
  auto r = Icp(model, data, Eigen::Isometry3d::Identity(), o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_LT((truth.inverse() * r->pose).translation().norm(), 0.01);
  EXPECT_NEAR(r->pose.linear()(2, 2), 1.0, 1e-9);
}

TEST(LocalizeIcpTest, ReportsTooFewPoints) {
  EXPECT_EQ(Icp({{0, 0, 0}}, ChairLike(100, 1), Eigen::Isometry3d::Identity(), {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  cloud::Points far;
  for (const auto& p : ChairLike(100, 2)) far.push_back(p + Eigen::Vector3f(10, 0, 0));
  EXPECT_EQ(Icp(ChairLike(100, 1), far, Eigen::Isometry3d::Identity(), {}).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

// A scan-like density: points on a 2 x 1 m plane, dense near x = 0.
cloud::Points ScannedPlane(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  cloud::Points p;
  for (int i = 0; i < n; ++i) {
    const float x = 2.0f * u(rng) * u(rng) * u(rng);
    p.emplace_back(x, u(rng), 0.f);
  }
  return p;
}

TEST(LocalizeNeuralGasTest, KeepsThePointCountAndBeatsRandomSampling) {
  const cloud::Points points = ScannedPlane(6000, 5);
  NeuralGasOptions o;
  auto gas = NeuralGas(points, o);
  ASSERT_TRUE(gas.ok()) << gas.status();
  EXPECT_EQ(gas->size(), 250u);
  const double gas_error = QuantizationError(points, *gas);
  double random_error = 0;
  for (uint64_t s = 0; s < 5; ++s) {
    std::mt19937_64 rng(s);
    cloud::Points pick;
    for (int i = 0; i < 250; ++i) pick.push_back(points[rng() % points.size()]);
    random_error += QuantizationError(points, pick) / 5;
  }
  EXPECT_LT(gas_error, 0.8 * random_error) << gas_error << " vs " << random_error;
}

TEST(LocalizeNeuralGasTest, RejectsTooFewPointsAndBadOptions) {
  EXPECT_EQ(NeuralGas(ScannedPlane(100, 1), {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  NeuralGasOptions o;
  o.t_max = 0;
  EXPECT_EQ(NeuralGas(ScannedPlane(1000, 1), o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LocalizeMatchQualityTest, ZeroForIdenticalSamplesAndTheOffsetWhenShifted) {
  const cloud::Points a = ChairLike(500, 6);
  const MatchQuality same = QualityOfSamples(a, a);
  EXPECT_EQ(same.d, 0);
  cloud::Points shifted;
  for (const auto& p : a) shifted.push_back(p + Eigen::Vector3f(0.004f, 0, 0));
  const MatchQuality near = QualityOfSamples(shifted, a);
  EXPECT_LE(near.d, 0.0041);
  EXPECT_GT(near.mu, 0.002);
}

TEST(LocalizeMatchQualityTest, RegisteredScanSmallerThanMisregistered) {
  const cloud::Points a = ChairLike(4000, 6);
  auto good = EvaluateMatch(a, a, {});
  ASSERT_TRUE(good.ok()) << good.status();
  EXPECT_EQ(good->distances.size(), 250u);
  cloud::Points shifted;
  for (const auto& p : a) shifted.push_back(p + Eigen::Vector3f(0.15f, 0.1f, 0));
  auto bad = EvaluateMatch(shifted, a, {});
  ASSERT_TRUE(bad.ok());
  EXPECT_GT(bad->d, 1.5 * good->d) << good->d;
}

TEST(LocalizeMatchQualityTest, SplitsTwoModes) {
  std::vector<double> d;
  for (int i = 0; i < 150; ++i) d.push_back(0.002 + 0.001 * (i % 5));
  for (int i = 0; i < 100; ++i) d.push_back(0.05 + 0.002 * (i % 10));
  const double split = ModeSplit(d);
  EXPECT_GT(split, 0.007);
  EXPECT_LT(split, 0.05);
  std::vector<double> one(100, 0.01);
  EXPECT_TRUE(std::isinf(ModeSplit(one)));
}

}  // namespace
}  // namespace percept::localize
