#include "core/learn/min_cut.h"

#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "core/learn/alpha_expansion.h"

namespace percept::learn {
namespace {

// The minimum of E over all 2^n labelings.
double BruteForceMinimum(const BinaryEnergy& energy) {
  const size_t n = energy.cost0.size();
  double best = std::numeric_limits<double>::infinity();
  std::vector<uint8_t> x(n);
  for (uint32_t code = 0; code < (1u << n); ++code) {
    for (size_t i = 0; i < n; ++i) x[i] = (code >> i) & 1;
    best = std::min(best, energy.Evaluate(x));
  }
  return best;
}

BinaryEnergy RandomSubmodular(std::mt19937& rng, size_t nodes, size_t pairs) {
  std::uniform_real_distribution<double> value(-2, 2), positive(0, 2);
  std::uniform_int_distribution<uint32_t> node(0, static_cast<uint32_t>(nodes - 1));
  BinaryEnergy energy;
  for (size_t i = 0; i < nodes; ++i) {
    energy.cost0.push_back(value(rng));
    energy.cost1.push_back(value(rng));
  }
  while (energy.pairs.size() < pairs) {
    BinaryPairTerm t;
    t.i = node(rng);
    t.j = node(rng);
    if (t.i == t.j) continue;
    t.e00 = value(rng);
    t.e11 = value(rng);
    t.e01 = value(rng);
    // e10 large enough to make the term submodular.
    t.e10 = t.e00 + t.e11 - t.e01 + positive(rng);
    energy.pairs.push_back(t);
  }
  return energy;
}

TEST(MinimizeBinary, MatchesBruteForceOnRandomSubmodularEnergies) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const BinaryEnergy energy = RandomSubmodular(rng, 10, 25);
    absl::StatusOr<BinaryMinimum> result = MinimizeBinary(energy);
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_NEAR(result->energy, BruteForceMinimum(energy), 1e-9) << "trial " << trial;
    EXPECT_NEAR(result->energy, energy.Evaluate(result->x), 1e-12);
  }
}

TEST(MinimizeBinary, CutsTheWeakBridgeBetweenTwoCliques) {
  // Nodes 0-3 prefer 0 weakly except node 3, 4-7 prefer 1; strong edges
  // inside each group, one weak edge (3, 4) between: the min cut keeps
  // the groups whole.
  BinaryEnergy energy;
  for (int i = 0; i < 8; ++i) {
    const bool left = i < 4;
    energy.cost0.push_back(left ? 0.0 : 1.0);
    energy.cost1.push_back(left ? 1.0 : 0.0);
  }
  energy.cost0[3] = 0.8;  // Node 3 alone would rather take 1.
  energy.cost1[3] = 0.0;
  for (uint32_t a = 0; a < 8; ++a) {
    for (uint32_t b = a + 1; b < 8; ++b) {
      const bool same = (a < 4) == (b < 4);
      if (!same && !(a == 3 && b == 4)) continue;
      const double w = same ? 1.0 : 0.1;
      energy.pairs.push_back({a, b, 0.0, w, w, 0.0});
    }
  }
  absl::StatusOr<BinaryMinimum> result = MinimizeBinary(energy);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->x, (std::vector<uint8_t>{0, 0, 0, 0, 1, 1, 1, 1}));
  EXPECT_NEAR(result->energy, 0.8 + 0.1, 1e-12);
}

TEST(MinimizeBinary, RejectsNonSubmodularPairsAndBadIndices) {
  BinaryEnergy energy;
  energy.cost0 = {0, 0};
  energy.cost1 = {0, 0};
  energy.pairs.push_back({0, 1, 1.0, 0.0, 0.0, 1.0});  // Repulsive: e00 + e11 > e01 + e10.
  absl::StatusOr<BinaryMinimum> result = MinimizeBinary(energy);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("not submodular"), std::string::npos);

  energy.pairs = {{0, 2, 0, 1, 1, 0}};
  EXPECT_EQ(MinimizeBinary(energy).status().code(), absl::StatusCode::kInvalidArgument);
  energy.pairs = {{1, 1, 0, 1, 1, 0}};
  EXPECT_EQ(MinimizeBinary(energy).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(MinCutGraph, ReusedWithNewCapacities) {
  // s -> 0 -> 1 -> t: the cut is the smallest of the three capacities.
  MinCutGraph graph(2, {{0, 1}});
  std::vector<uint8_t> sink_side;
  EXPECT_NEAR(graph.Solve({3, 0}, {0, 5}, {2}, {0}, &sink_side), 2.0, 1e-12);
  EXPECT_EQ(sink_side, (std::vector<uint8_t>{0, 1}));
  EXPECT_NEAR(graph.Solve({1, 0}, {0, 5}, {2}, {0}, &sink_side), 1.0, 1e-12);
  EXPECT_EQ(sink_side, (std::vector<uint8_t>{1, 1}));
}

}  // namespace
}  // namespace percept::learn
