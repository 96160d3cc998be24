#include "core/rgbd/lp_inference.h"

#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace percept::rgbd {
namespace {

PairwiseEnergy RandomEnergy(int nodes, int labels, std::vector<std::pair<int, int>> edges,
                            uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-2, 2);
  PairwiseEnergy e;
  e.nodes = nodes;
  e.labels = labels;
  for (int i = 0; i < nodes * labels; ++i) e.unary.push_back(u(rng));
  e.edges = std::move(edges);
  // Arbitrary (non-associative, asymmetric) pairwise tables.
  for (size_t k = 0; k < e.edges.size() * labels * labels; ++k) e.pairwise.push_back(u(rng));
  return e;
}

double ExhaustiveMinimum(const PairwiseEnergy& e, std::vector<int32_t>* best) {
  std::vector<int32_t> x(e.nodes, 0);
  double min = std::numeric_limits<double>::infinity();
  while (true) {
    const double v = e.Evaluate(x);
    if (v < min) min = v, *best = x;
    int i = 0;
    while (i < e.nodes && ++x[i] == e.labels) x[i++] = 0;
    if (i == e.nodes) break;
  }
  return min;
}

void ExpectRowsSumToOne(const LpResult& r, int labels) {
  for (size_t i = 0; i < r.labels.size(); ++i) {
    double sum = 0;
    for (int l = 0; l < labels; ++l) {
      const double m = r.marginals[i * labels + l];
      EXPECT_GE(m, 0);
      EXPECT_LE(m, 1);
      sum += m;
    }
    EXPECT_NEAR(sum, 1, 1e-9);
  }
}

TEST(LpInference, TreesAreTightIntegralAndMatchExhaustiveSearch) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    // A random tree on 6 nodes: node i > 0 hangs from a random earlier node.
    std::mt19937_64 rng(seed);
    std::vector<std::pair<int, int>> edges;
    for (int i = 1; i < 6; ++i) {
      edges.emplace_back(std::uniform_int_distribution<int>(0, i - 1)(rng), i);
    }
    const PairwiseEnergy e = RandomEnergy(6, 3, edges, seed * 7);
    std::vector<int32_t> best;
    const double min = ExhaustiveMinimum(e, &best);
    auto r = SolveLpRelaxation(e);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->integral) << "seed " << seed;
    EXPECT_NEAR(r->lower_bound, min, 1e-7) << "seed " << seed;
    EXPECT_NEAR(r->energy, min, 1e-7) << "seed " << seed;
    EXPECT_EQ(r->labels, best) << "seed " << seed;
    ExpectRowsSumToOne(*r, 3);
  }
}

TEST(LpInference, CyclesBoundTheMinimumAndAreExactWhenIntegral) {
  int integral = 0;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    // A 2x3 grid with both diagonals of one cell: cycles of length 3 and 4.
    const PairwiseEnergy e = RandomEnergy(
        6, 3, {{0, 1}, {1, 2}, {3, 4}, {4, 5}, {0, 3}, {1, 4}, {2, 5}, {0, 4}, {1, 3}}, seed);
    std::vector<int32_t> best;
    const double min = ExhaustiveMinimum(e, &best);
    auto r = SolveLpRelaxation(e);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_LE(r->lower_bound, min + 1e-7) << "seed " << seed;
    EXPECT_GE(r->energy, min - 1e-7);
    ExpectRowsSumToOne(*r, 3);
    if (r->integral) {
      ++integral;
      EXPECT_NEAR(r->energy, min, 1e-7) << "seed " << seed;
      EXPECT_NEAR(r->lower_bound, min, 1e-7) << "seed " << seed;
    }
  }
  EXPECT_GT(integral, 0);
}

TEST(LpInference, FrustratedCycleIsFractional) {
  // Three nodes, two labels, every edge wants its ends to differ: no labeling
  // satisfies all three, the relaxation puts 1/2 everywhere.
  PairwiseEnergy e;
  e.nodes = 3;
  e.labels = 2;
  e.unary.assign(6, 0);
  e.edges = {{0, 1}, {1, 2}, {0, 2}};
  for (int k = 0; k < 3; ++k) e.pairwise.insert(e.pairwise.end(), {1, 0, 0, 1});
  auto r = SolveLpRelaxation(e);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->integral);
  EXPECT_NEAR(r->lower_bound, 0, 1e-9);
  EXPECT_GE(r->energy, 1 - 1e-9);  // Every labeling breaks an edge; the bound is 0.
  for (double m : r->marginals) EXPECT_NEAR(m, 0.5, 1e-9);
}

TEST(LpInference, DeadEndEliminationKeepsTheLpOptimum) {
  // A 6 x 6 grid (cyclic) with unaries of spread 6 and pairwise of spread 1:
  // many labels are dominated; the reduced LP must reach the full LP's optimum.
  std::vector<std::pair<int, int>> edges;
  for (int v = 0; v < 6; ++v) {
    for (int u = 0; u < 6; ++u) {
      if (u + 1 < 6) edges.emplace_back(v * 6 + u, v * 6 + u + 1);
      if (v + 1 < 6) edges.emplace_back(v * 6 + u, (v + 1) * 6 + u);
    }
  }
  int reduced = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    PairwiseEnergy e = RandomEnergy(36, 3, edges, seed);
    for (double& u : e.unary) u *= 3;
    for (double& p : e.pairwise) p *= 0.25;
    LpOptions full;
    full.eliminate_dominated = false;
    auto a = SolveLpRelaxation(e, {}, full);
    auto b = SolveLpRelaxation(e);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->lp_nodes, 36);
    EXPECT_NEAR(a->lower_bound, b->lower_bound, 1e-7) << "seed " << seed;
    EXPECT_LE(b->lp_nodes, 36);
    reduced += b->lp_nodes < 36;
    if (a->integral && b->integral) {
      EXPECT_NEAR(a->energy, b->energy, 1e-7) << "seed " << seed;
    }
    ExpectRowsSumToOne(*b, 3);
  }
  EXPECT_EQ(reduced, 20);  // Elimination fixes some nodes on every one of these.
}

TEST(LpInference, RejectsInconsistentEnergies) {
  PairwiseEnergy e = RandomEnergy(3, 2, {{0, 1}}, 1);
  e.unary.pop_back();
  EXPECT_EQ(SolveLpRelaxation(e).status().code(), absl::StatusCode::kInvalidArgument);
  e = RandomEnergy(3, 2, {{0, 3}}, 1);
  EXPECT_EQ(SolveLpRelaxation(e).status().code(), absl::StatusCode::kInvalidArgument);
  e = RandomEnergy(3, 2, {{0, 1}}, 1);
  e.pairwise[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(SolveLpRelaxation(e).status().code(), absl::StatusCode::kInvalidArgument);
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_EQ(SolveLpRelaxation(RandomEnergy(3, 2, {{0, 1}}, 1), cancel).status().code(),
            absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace percept::rgbd
