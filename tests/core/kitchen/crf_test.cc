#include <random>

#include <gtest/gtest.h>

#include "core/kitchen/crf.h"

namespace percept::kitchen {
namespace {

// A chain of items whose label follows the sign of feature 0, neighbours
// mostly agreeing.
std::vector<CrfGraph> Chains(int graphs, int items, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.35);
  std::vector<CrfGraph> out;
  for (int g = 0; g < graphs; ++g) {
    CrfGraph graph;
    int label = 0;
    for (int i = 0; i < items; ++i) {
      if (i % 4 == 0) label = static_cast<int>(rng() % 3);
      graph.features.push_back({label + noise(rng), noise(rng)});
      graph.labels.push_back(label);
      if (i > 0) graph.edges.emplace_back(i - 1, i);
    }
    out.push_back(std::move(graph));
  }
  return out;
}

TEST(Crf, PseudoLikelihoodGradientMatchesFiniteDifferences) {
  Crf crf({"a", "b", "c"}, 2);
  std::vector<CrfGraph> graphs = Chains(3, 12, 1);
  for (auto& g : graphs) {
    for (auto& x : g.features) x = crf.Scaled(x);
  }
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 0.5);
  std::vector<double> w(crf.weights().size());
  for (double& v : w) v = n(rng);
  std::vector<double> gradient;
  crf.Objective(graphs, w, 0.3, &gradient);
  const double h = 1e-6;
  for (size_t k = 0; k < w.size(); ++k) {
    std::vector<double> plus = w, minus = w;
    plus[k] += h;
    minus[k] -= h;
    const double numeric =
        (crf.Objective(graphs, plus, 0.3, nullptr) - crf.Objective(graphs, minus, 0.3, nullptr)) /
        (2 * h);
    EXPECT_NEAR(gradient[k], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << "weight " << k;
  }
}

TEST(Crf, LearnsAndInfersHeldOutChains) {
  auto crf = Crf::Train({"a", "b", "c"}, Chains(20, 16, 2), CrfOptions{});
  ASSERT_TRUE(crf.ok()) << crf.status();
  int right = 0, total = 0;
  for (const CrfGraph& g : Chains(10, 16, 3)) {
    auto r = crf->Infer(g, CrfOptions{});
    ASSERT_TRUE(r.ok());
    for (size_t i = 0; i < g.labels.size(); ++i) right += r->labels[i] == g.labels[i], ++total;
  }
  EXPECT_GT(static_cast<double>(right) / total, 0.9);
}

TEST(Crf, LoopyBeliefPropagationMatchesExactOnATree) {
  auto crf = Crf::Train({"a", "b", "c"}, Chains(10, 16, 4), CrfOptions{});
  ASSERT_TRUE(crf.ok());
  const CrfGraph g = Chains(1, 8, 5)[0];
  CrfOptions exact, loopy;
  loopy.max_exact_states = 1;
  loopy.bp_iterations = 100;
  auto a = crf->Infer(g, exact), b = crf->Infer(g, loopy);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(a->exact);
  EXPECT_FALSE(b->exact);
  for (size_t i = 0; i < g.labels.size(); ++i) {
    for (int l = 0; l < 3; ++l) EXPECT_NEAR(a->marginals[i][l], b->marginals[i][l], 1e-3);
  }
}

TEST(Crf, RejectsBadInputAndRoundTrips) {
  EXPECT_EQ(Crf::Train({"a", "b"}, {}, CrfOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  auto crf = Crf::Train({"a", "b", "c"}, Chains(2, 8, 6), CrfOptions{});
  ASSERT_TRUE(crf.ok());
  CrfGraph bad;
  bad.features = {{1.0}};  // One feature, the model has two.
  EXPECT_EQ(crf->Infer(bad, CrfOptions{}).status().code(), absl::StatusCode::kInvalidArgument);
  bad.features = {{1.0, std::nan("")}};
  EXPECT_EQ(crf->Infer(bad, CrfOptions{}).status().code(), absl::StatusCode::kInvalidArgument);
  v1::KitchenCrf proto;
  crf->ToProto(&proto);
  auto back = Crf::FromProto(proto);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->weights(), crf->weights());
  proto.mutable_weights()->RemoveLast();
  EXPECT_EQ(Crf::FromProto(proto).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::kitchen
