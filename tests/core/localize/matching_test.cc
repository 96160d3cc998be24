#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "core/localize/icp.h"
#include "core/localize/icp_target.h"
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

// keep_height: yaw and a horizontal shift only. Data whose seat lies 3 cm
// lower than the model's (a thick seat seen from below) pull a fit free in
// height down; the kept height stays where it started while the yaw and
// the shift are still found.
TEST(LocalizeIcpTest, KeepHeightFitsOnlyYawAndAHorizontalShift) {
  const cloud::Points model = ChairLike(2000, 3);
  const Eigen::Isometry3d truth = YawPose(-0.4, {0.3, 0.2, 0.0});
  cloud::Points data;
  for (auto m : ChairLike(2000, 4)) {
    if (m.z() == 0.45f) m.z() = 0.42f;
    data.push_back((truth * m.cast<double>()).cast<float>());
  }
  IcpOptions o;
  o.upright = true;
  auto free = Icp(model, data, Eigen::Isometry3d::Identity(), o);
  o.keep_height = true;
  auto kept = Icp(model, data, Eigen::Isometry3d::Identity(), o);
  ASSERT_TRUE(free.ok() && kept.ok());
  EXPECT_LT(free->pose.translation().z(), -0.01);
  EXPECT_EQ(kept->pose.translation().z(), 0.0);
  EXPECT_LT((truth.inverse() * kept->pose).translation().norm(), 0.01);
  EXPECT_LT(Eigen::AngleAxisd((truth.inverse() * kept->pose).linear()).angle(), 0.01);
}

// Two vertical walls of a corner (x = 0 and y = 0, 6 to 60 cm from it, 50
// cm high) on a 3 cm grid, offset by `offset` metres along each wall's
// horizontal axis, with the walls' normals.
void CornerWalls(double offset, cloud::Points* points, cloud::Points* normals) {
  for (int i = 2; i <= 20; ++i)
    for (int k = 0; k <= 16; ++k) {
      const float along = static_cast<float>(0.03 * i + offset), z = static_cast<float>(0.03 * k);
      points->emplace_back(0.f, along, z), normals->emplace_back(1.f, 0.f, 0.f);
      points->emplace_back(along, 0.f, z), normals->emplace_back(0.f, 1.f, 0.f);
    }
}

// Upright point to plane: data sampled 1 cm beside the model's 3 cm grid
// points pull a point-to-point fit toward the nearest grid points (it ends
// 6 cm and 5 degrees off); the distances to the walls' planes do not, so
// the upright point-to-plane fit (yaw and a horizontal shift) recovers the
// pose (without it, point_to_plane with upright was point to point).
TEST(LocalizeIcpTest, UprightPointToPlaneIsNotPulledToTheModelsSampling) {
  cloud::Points model, normals, beside, unused;
  CornerWalls(0, &model, &normals);
  CornerWalls(0.01, &beside, &unused);
  const IcpTarget target(model, normals);
  const Eigen::Isometry3d truth = YawPose(0.08, {0.04, -0.03, 0.0});
  IcpOptions o;
  o.upright = o.keep_height = true;
  o.max_distance = 0.1;
  o.min_distance = 0.02;
  o.iterations = 60;
  const cloud::Points data = Transformed(beside, truth);
  auto point = Icp(data, target, Eigen::Isometry3d::Identity(), o);
  o.point_to_plane = true;
  auto plane = Icp(data, target, Eigen::Isometry3d::Identity(), o);
  ASSERT_TRUE(point.ok() && plane.ok());
  const auto [point_metres, point_radians] = PoseError(truth.inverse(), point->pose);
  const auto [plane_metres, plane_radians] = PoseError(truth.inverse(), plane->pose);
  EXPECT_GT(point_metres, 0.01);
  EXPECT_LT(plane_metres, 0.001);
  EXPECT_LT(plane_radians, 0.05 * M_PI / 180);
  EXPECT_EQ(plane->pose.translation().z(), 0.0);
  EXPECT_NEAR(plane->pose.linear()(2, 2), 1.0, 1e-9);
}

TEST(LocalizeIcpTest, ReportsTooFewPoints) {
  EXPECT_EQ(Icp({{0, 0, 0}}, ChairLike(100, 1), Eigen::Isometry3d::Identity(), {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  cloud::Points far;
  for (const auto& p : ChairLike(100, 2)) far.push_back(p + Eigen::Vector3f(10, 0, 0));
  EXPECT_EQ(Icp(ChairLike(100, 1), far, Eigen::Isometry3d::Identity(), {}).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

// The search bounded by the ICP's limit (icp.cc) pairs exactly the points
// a brute-force nearest neighbour pairs: one iteration's pairs and rms.
TEST(LocalizeIcpTest, PairsExactlyThePointsWithinTheLimitAsBruteForce) {
  const cloud::Points data = ChairLike(2000, 2);
  const cloud::Points model = Transformed(ChairLike(400, 1), YawPose(0.05, {0.02, -0.01, 0.01}));
  const IcpTarget target(data);
  for (const double limit : {0.005, 0.01, 0.03, 0.3}) {
    IcpOptions o;
    o.iterations = 1;
    o.max_distance = o.min_distance = limit;
    o.min_pairs = 3;
    auto r = Icp(model, target, Eigen::Isometry3d::Identity(), o);
    ASSERT_TRUE(r.ok()) << r.status();
    int pairs = 0;
    double sum_sq = 0;
    for (const auto& m : model) {
      float best = std::numeric_limits<float>::max();
      for (const auto& d : data) best = std::min(best, (m - d).squaredNorm());
      if (best <= limit * limit) ++pairs, sum_sq += best;
    }
    EXPECT_EQ(r->pairs, pairs) << limit;
    EXPECT_NEAR(r->rms, std::sqrt(sum_sq / pairs), 1e-6) << limit;
  }
}

// Later iterations start each search from the previous iteration's pair
// (a bound, cell grid or kd-tree, icp.cc): n iterations end where n - 1
// iterations and one fresh iteration from their pose end.
TEST(LocalizeIcpTest, WarmStartedSearchesPairAsFreshOnes) {
  const cloud::Points data = ChairLike(3000, 2);
  const cloud::Points model = Transformed(ChairLike(500, 1), YawPose(0.1, {0.03, -0.02, 0.01}));
  const IcpTarget target(data);
  for (const double limit : {0.008, 0.02, 0.1}) {
    IcpOptions o;
    o.max_distance = o.min_distance = limit;
    o.tolerance = 0;
    o.min_pairs = 3;
    o.iterations = 1;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    for (int n = 1; n <= 6; ++n) {
      auto step = Icp(model, target, pose, o);
      IcpOptions more = o;
      more.iterations = n;
      auto whole = Icp(model, target, Eigen::Isometry3d::Identity(), more);
      ASSERT_TRUE(step.ok() && whole.ok());
      EXPECT_EQ(whole->pairs, step->pairs) << limit << " " << n;
      EXPECT_EQ(whole->rms, step->rms) << limit << " " << n;
      EXPECT_TRUE(whole->pose.isApprox(step->pose, 1e-12)) << limit << " " << n;
      pose = whole->pose;
    }
  }
}

// An ICP stopped after some iterations and started again from its pose
// with the limit it had reached (how the localizer resumes its pruned
// upright fits) ends where one uninterrupted run ends.
TEST(LocalizeIcpTest, ResumedRunEqualsOneRun) {
  const cloud::Points data = ChairLike(3000, 2);
  const cloud::Points model = Transformed(ChairLike(500, 1), YawPose(0.2, {0.06, -0.04, 0.0}));
  const IcpTarget target(data);
  IcpOptions o;
  o.upright = true;
  o.iterations = 20;
  o.max_distance = 0.3;
  o.min_distance = 0.05;
  o.shrink = 0.85;
  auto whole = Icp(model, target, Eigen::Isometry3d::Identity(), o);
  IcpOptions head = o, rest = o;
  head.iterations = 6;
  auto first = Icp(model, target, Eigen::Isometry3d::Identity(), head);
  ASSERT_TRUE(whole.ok() && first.ok());
  ASSERT_FALSE(first->converged);
  for (int k = 0; k < head.iterations; ++k)
    rest.max_distance = std::max(o.min_distance, rest.max_distance * o.shrink);
  rest.iterations = o.iterations - head.iterations;
  auto second = Icp(model, target, first->pose, rest);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second->iterations + head.iterations, whole->iterations);
  EXPECT_EQ(second->pairs, whole->pairs);
  EXPECT_EQ(second->rms, whole->rms);
  EXPECT_TRUE(second->pose.isApprox(whole->pose, 1e-12));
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

// The paper's update over every rank, each step fully sorted: what
// NeuralGas computes with its rank selection and truncation (neural_gas.cc).
cloud::Points ReferenceGas(const cloud::Points& input, const NeuralGasOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::vector<size_t> pick(input.size());
  std::iota(pick.begin(), pick.end(), 0);
  std::shuffle(pick.begin(), pick.end(), rng);
  const size_t n = o.samples;
  cloud::Points w(n);
  for (size_t i = 0; i < n; ++i) w[i] = input[pick[i]];
  std::uniform_int_distribution<size_t> any(0, input.size() - 1);
  for (int t = 0; t < o.t_max; ++t) {
    const double frac = static_cast<double>(t) / o.t_max;
    const double lambda = o.lambda_initial * std::pow(o.lambda_final / o.lambda_initial, frac);
    const double eps = o.epsilon_initial * std::pow(o.epsilon_final / o.epsilon_initial, frac);
    const Eigen::Vector3f xi = input[any(rng)];
    std::vector<float> dist(n);
    for (size_t i = 0; i < n; ++i) dist[i] = (w[i] - xi).squaredNorm();
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return dist[a] < dist[b] || (dist[a] == dist[b] && a < b);
    });
    for (size_t k = 0; k < n; ++k)
      w[order[k]] +=
          static_cast<float>(eps * std::exp(-static_cast<double>(k) / lambda)) * (xi - w[order[k]]);
  }
  return w;
}

TEST(LocalizeNeuralGasTest, EqualsTheFullySortedReference) {
  const cloud::Points points = ScannedPlane(3000, 7);
  for (const int samples : {20, 250}) {
    NeuralGasOptions o;
    o.samples = samples;
    o.t_max = 3000;
    auto gas = NeuralGas(points, o);
    ASSERT_TRUE(gas.ok()) << gas.status();
    const cloud::Points reference = ReferenceGas(points, o);
    double worst = 0;
    for (int i = 0; i < samples; ++i)
      worst = std::max<double>(worst, ((*gas)[i] - reference[i]).norm());
    EXPECT_LT(worst, 1e-5) << samples << " samples";
  }
}

// Points on a 1/16 m grid: many units at equal distances (ties go by
// index) and distances whose low bits are all zero (the rank sort skips
// digits every key shares) until the units move off the grid.
TEST(LocalizeNeuralGasTest, EqualsTheFullySortedReferenceOnAGrid) {
  cloud::Points points;
  for (int x = 0; x < 20; ++x)
    for (int y = 0; y < 20; ++y)
      for (int z = 0; z < 3; ++z) points.push_back(0.0625f * Eigen::Vector3f(x, y, z));
  NeuralGasOptions o;
  o.t_max = 400;
  auto gas = NeuralGas(points, o);
  ASSERT_TRUE(gas.ok()) << gas.status();
  const cloud::Points reference = ReferenceGas(points, o);
  double worst = 0;
  for (int i = 0; i < o.samples; ++i)
    worst = std::max<double>(worst, ((*gas)[i] - reference[i]).norm());
  EXPECT_LT(worst, 1e-6);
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
