#include "core/learn/alpha_expansion.h"

#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace percept::learn {
namespace {

AssociativeEnergy RandomEnergy(std::mt19937& rng, int nodes, int labels, int edges) {
  std::uniform_real_distribution<float> cost(-1, 1), gain(0, 1);
  std::uniform_int_distribution<uint32_t> node(0, static_cast<uint32_t>(nodes - 1));
  AssociativeEnergy energy;
  energy.unary.resize(nodes, labels);
  for (int i = 0; i < nodes; ++i) {
    for (int k = 0; k < labels; ++k) energy.unary(i, k) = cost(rng);
  }
  while (static_cast<int>(energy.edges.size()) < edges) {
    const uint32_t i = node(rng), j = node(rng);
    if (i != j) energy.edges.emplace_back(i, j);
  }
  energy.reward.resize(edges, labels);
  for (int e = 0; e < edges; ++e) {
    for (int k = 0; k < labels; ++k) energy.reward(e, k) = gain(rng);
  }
  return energy;
}

double BruteForceMinimum(const AssociativeEnergy& energy) {
  const int n = static_cast<int>(energy.num_nodes()), k = energy.num_labels();
  std::vector<int32_t> y(n, 0);
  double best = std::numeric_limits<double>::infinity();
  while (true) {
    best = std::min(best, energy.Evaluate(y));
    int i = 0;
    while (i < n && ++y[i] == k) y[i++] = 0;
    if (i == n) break;
  }
  return best;
}

TEST(MinimizeAssociative, TwoLabelsIsExact) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 30; ++trial) {
    const AssociativeEnergy energy = RandomEnergy(rng, 12, 2, 30);
    absl::StatusOr<ExpansionResult> result = MinimizeAssociative(energy);
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_TRUE(result->exact);
    EXPECT_NEAR(result->energy, BruteForceMinimum(energy), 1e-5) << "trial " << trial;
  }
}

TEST(MinimizeAssociative, ExpansionIsCloseToTheOptimumAndNeverWorseThanItsStart) {
  std::mt19937 rng(11);
  int optimal = 0;
  const int trials = 30;
  for (int trial = 0; trial < trials; ++trial) {
    const AssociativeEnergy energy = RandomEnergy(rng, 8, 3, 16);
    absl::StatusOr<ExpansionResult> result = MinimizeAssociative(energy);
    ASSERT_TRUE(result.ok());
    EXPECT_FALSE(result->exact);
    const double best = BruteForceMinimum(energy);
    EXPECT_GE(result->energy, best - 1e-5);
    EXPECT_NEAR(result->energy, energy.Evaluate(result->labels), 1e-5);
    const std::vector<int32_t> start(8, 0);
    absl::StatusOr<ExpansionResult> seeded = MinimizeAssociative(energy, {}, {}, start);
    ASSERT_TRUE(seeded.ok());
    EXPECT_LE(seeded->energy, energy.Evaluate(start) + 1e-6);
    if (result->energy < best + 1e-5) ++optimal;
  }
  // Expansion moves are large: on small random associative energies they
  // almost always reach the global minimum.
  EXPECT_GE(optimal, trials * 8 / 10);
}

TEST(MinimizeAssociative, StrongEdgesSmoothANoisyChain) {
  // 30 nodes in a chain, truth 0 (first third), 1, 2; every fifth node has
  // a unary that prefers the next label. Edges of reward 1 restore the truth.
  const int n = 30;
  AssociativeEnergy energy;
  energy.unary = RowMatrixXf::Constant(n, 3, 1.0f);
  for (int i = 0; i < n; ++i) {
    const int truth = i / 10;
    const int shown = i % 5 == 2 ? (truth + 1) % 3 : truth;
    energy.unary(i, shown) = 0.0f;
  }
  for (uint32_t i = 0; i + 1 < n; ++i) energy.edges.emplace_back(i, i + 1);
  energy.reward = RowMatrixXf::Constant(n - 1, 3, 1.0f);
  absl::StatusOr<ExpansionResult> result = MinimizeAssociative(energy);
  ASSERT_TRUE(result.ok());
  for (int i = 0; i < n; ++i) EXPECT_EQ(result->labels[i], i / 10) << "node " << i;
}

TEST(MinimizeAssociative, RejectsNegativeRewardsAndBadEdges) {
  AssociativeEnergy energy;
  energy.unary = RowMatrixXf::Zero(3, 3);
  energy.edges = {{0, 1}};
  energy.reward = RowMatrixXf::Constant(1, 3, -0.5f);
  absl::StatusOr<ExpansionResult> result = MinimizeAssociative(energy);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("reward"), std::string::npos);

  energy.reward.setZero();
  energy.edges = {{0, 3}};
  EXPECT_EQ(MinimizeAssociative(energy).status().code(), absl::StatusCode::kInvalidArgument);
  energy.edges = {{0, 1}};
  EXPECT_EQ(MinimizeAssociative(energy, {}, {}, {0, 1}).status().code(),
            absl::StatusCode::kInvalidArgument);
  ExpansionOptions options;
  options.max_cycles = 0;
  result = MinimizeAssociative(energy, options);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("max_cycles"), std::string::npos);
}

TEST(MinimizeAssociative, StopsWhenCancelled) {
  std::mt19937 rng(5);
  const AssociativeEnergy energy = RandomEnergy(rng, 50, 4, 100);
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_EQ(MinimizeAssociative(energy, {}, cancel).status().code(), absl::StatusCode::kCancelled);
}

TEST(MinimizeAssociative, EmptyAndSingleLabelEnergies) {
  AssociativeEnergy empty;
  empty.unary.resize(0, 3);
  absl::StatusOr<ExpansionResult> result = MinimizeAssociative(empty);
  ASSERT_TRUE(result.ok());
  EXPECT_TRUE(result->labels.empty());
  AssociativeEnergy single;
  single.unary = RowMatrixXf::Constant(2, 1, 0.5f);
  single.edges = {{0, 1}};
  single.reward = RowMatrixXf::Constant(1, 1, 2.0f);
  result = MinimizeAssociative(single);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->labels, (std::vector<int32_t>{0, 0}));
  EXPECT_NEAR(result->energy, -1.0, 1e-6);
}

}  // namespace
}  // namespace percept::learn
