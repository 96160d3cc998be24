#include "core/learn/max_margin.h"

#include <array>
#include <limits>
#include <random>

#include <dlib/optimization.h>
#include <gtest/gtest.h>

namespace percept::learn {
namespace {

constexpr int kTwo = 2;

// Every labeling of n nodes with k classes, in lexicographic order.
std::vector<std::vector<int32_t>> AllLabelings(int n, int k) {
  std::vector<std::vector<int32_t>> all;
  std::vector<int32_t> y(n, 0);
  while (true) {
    all.push_back(y);
    int i = 0;
    while (i < n && ++y[i] == k) y[i++] = 0;
    if (i == n) break;
  }
  return all;
}

double Hamming(const std::vector<int32_t>& a, const std::vector<int32_t>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d += a[i] != b[i];
  return d;
}

Eigen::VectorXd Pack(const AssociativeWeights& w) {
  const Eigen::Index k = w.node.rows(), dn = w.node.cols(), de = w.edge.cols();
  Eigen::VectorXd v(k * (de + dn));
  for (Eigen::Index c = 0; c < k; ++c) {
    for (Eigen::Index d = 0; d < de; ++d) v[c * de + d] = w.edge(c, d);
    for (Eigen::Index d = 0; d < dn; ++d) v[k * de + c * dn + d] = w.node(c, d);
  }
  return v;
}

// The exact optimum of the max-margin QP of one small network, from its
// dual over every labeling (dlib's SMO). With `edges_fixed_at_zero` the
// edge weights are held at 0 (the dual then has only the node part).
// Returns w in the learner's layout and, in dual_edge_part,
// G_e^T alpha (the unconstrained optimum of w_e).
struct QpOptimum {
  Eigen::VectorXd w;
  Eigen::VectorXd dual_edge_part;
  double objective = 0;
};

double Objective(const AssociativeExample& example, int k, double c, const Eigen::VectorXd& w) {
  const double n = static_cast<double>(example.labels.size());
  const Eigen::VectorXd truth = JointFeature(example, example.labels, k);
  double worst = 0;
  for (const auto& y : AllLabelings(static_cast<int>(n), k)) {
    const double risk =
        (Hamming(y, example.labels) + w.dot(JointFeature(example, y, k) - truth)) / n;
    worst = std::max(worst, risk);
  }
  return 0.5 * w.squaredNorm() + c * worst;
}

QpOptimum SolveExactly(const AssociativeExample& example, int k, double c,
                       bool edges_fixed_at_zero) {
  const int n = static_cast<int>(example.labels.size());
  const auto labelings = AllLabelings(n, k);
  const Eigen::VectorXd truth = JointFeature(example, example.labels, k);
  const long dims = truth.size(), m = static_cast<long>(labelings.size());
  const long edge_dims = k * example.edge_features.cols();
  Eigen::MatrixXd g(m, dims);
  dlib::matrix<double, 0, 1> b(m), alpha(m);
  for (long r = 0; r < m; ++r) {
    g.row(r) = (truth - JointFeature(example, labelings[r], k)).transpose() / n;
    b(r) = Hamming(labelings[r], example.labels) / n;
    alpha(r) = c / static_cast<double>(m);
  }
  Eigen::MatrixXd free_part = g;
  if (edges_fixed_at_zero) free_part.leftCols(edge_dims).setZero();
  const Eigen::MatrixXd q = free_part * free_part.transpose();
  dlib::matrix<double> dq(m, m);
  for (long r = 0; r < m; ++r) {
    for (long s = 0; s < m; ++s) dq(r, s) = q(r, s);
  }
  dlib::solve_qp_using_smo(dq, b, alpha, 1e-12, 1000000);
  Eigen::VectorXd a(m);
  for (long r = 0; r < m; ++r) a[r] = alpha(r);
  QpOptimum optimum;
  optimum.w = free_part.transpose() * a;
  optimum.dual_edge_part = (g.transpose() * a).head(edge_dims);
  optimum.objective = Objective(example, k, c, optimum.w);
  return optimum;
}

// Eight nodes in two groups of four (labels 0 and 1) with a noisy node
// feature and a bias; edges inside the groups and one bridge (3, 4).
AssociativeExample TwoGroups() {
  AssociativeExample example;
  const float f[8] = {1.0f, 0.8f, -0.3f, 1.2f, -1.0f, -0.7f, 0.4f, -1.1f};
  example.node_features.resize(8, 2);
  for (int i = 0; i < 8; ++i) {
    example.node_features(i, 0) = f[i];
    example.node_features(i, 1) = 1.0f;
    example.labels.push_back(i < 4 ? 0 : 1);
  }
  for (uint32_t base : {0u, 4u}) {
    for (auto [a, b] : NodePairs{{0, 1}, {1, 2}, {2, 3}, {0, 2}, {1, 3}}) {
      example.edges.emplace_back(base + a, base + b);
    }
  }
  example.edges.emplace_back(3, 4);
  example.edge_features = RowMatrixXf::Ones(static_cast<Eigen::Index>(example.edges.size()), 1);
  return example;
}

MaxMarginOptions Precise(double c) {
  MaxMarginOptions options;
  options.c = c;
  options.epsilon = 1e-8;
  options.max_iterations = 20000;
  options.threads = 1;
  return options;
}

TEST(LearnMaxMargin, ReachesTheExactQpOptimumOfASmallNetwork) {
  const AssociativeExample example = TwoGroups();
  const double c = 5.0;
  const QpOptimum exact = SolveExactly(example, kTwo, c, false);
  // The associative constraint is inactive here, so the unconstrained dual
  // is the whole problem.
  ASSERT_GT(exact.w[0], 1e-3);
  ASSERT_GT(exact.w[1], 1e-3);

  absl::StatusOr<MaxMarginResult> learned = LearnMaxMargin({example}, kTwo, Precise(c));
  ASSERT_TRUE(learned.ok()) << learned.status();
  const Eigen::VectorXd w = Pack(learned->weights);
  EXPECT_NEAR(Objective(example, kTwo, c, w), exact.objective, 1e-5);
  EXPECT_NEAR(learned->objective, exact.objective, 1e-5);
  // Strong convexity: |w - w*|^2 <= 2 (h(w) - h(w*)).
  EXPECT_LT((w - exact.w).norm(), 1e-2)
      << "learned " << w.transpose() << "\nexact   " << exact.w.transpose();
}

TEST(LearnMaxMargin, EdgeWeightsStayNonNegativeWhenNeighboursDisagree) {
  // A chain whose hand labels alternate: without the constraint the best
  // edge weights would be negative (repulsive); the associative QP holds
  // them at 0 and matches the exact optimum over node weights alone.
  AssociativeExample example;
  const float f[8] = {0.9f, -1.0f, 0.2f, -0.8f, 1.1f, 0.3f, 0.7f, -0.6f};
  example.node_features.resize(8, 2);
  for (int i = 0; i < 8; ++i) {
    example.node_features(i, 0) = f[i];
    example.node_features(i, 1) = 1.0f;
    example.labels.push_back(i % 2);
  }
  for (uint32_t i = 0; i + 1 < 8; ++i) example.edges.emplace_back(i, i + 1);
  example.edge_features = RowMatrixXf::Ones(7, 1);
  const double c = 5.0;
  const QpOptimum exact = SolveExactly(example, kTwo, c, true);
  // KKT of w_e >= 0: the unconstrained direction of w_e points below zero.
  ASSERT_LE(exact.dual_edge_part.maxCoeff(), 1e-9);

  absl::StatusOr<MaxMarginResult> learned = LearnMaxMargin({example}, kTwo, Precise(c));
  ASSERT_TRUE(learned.ok()) << learned.status();
  EXPECT_GE(learned->weights.edge.minCoeff(), 0.0f);
  EXPECT_LT(learned->weights.edge.maxCoeff(), 1e-4);
  const Eigen::VectorXd w = Pack(learned->weights);
  EXPECT_NEAR(Objective(example, kTwo, c, w), exact.objective, 1e-5);
  EXPECT_LT((w - exact.w).norm(), 1e-2);
}

// A random network of two or three groups: nodes of group g get label g
// and a one-hot feature that is wrong for a quarter of them; edges join
// random pairs inside a group (features [1, 1]) and a few across
// (features [1, 0]).
AssociativeExample RandomGroups(std::mt19937& rng, int nodes, int groups) {
  AssociativeExample example;
  std::uniform_real_distribution<double> unit(0, 1);
  std::uniform_int_distribution<uint32_t> pick(0, static_cast<uint32_t>(nodes - 1));
  example.node_features = RowMatrixXf::Zero(nodes, groups + 1);
  for (int i = 0; i < nodes; ++i) {
    const int label = i * groups / nodes;
    example.labels.push_back(label);
    const int shown = unit(rng) < 0.25 ? (label + 1) % groups : label;
    example.node_features(i, shown) = 1.0f;
    example.node_features(i, groups) = 1.0f;
  }
  std::vector<std::array<float, 2>> features;
  while (example.edges.size() < static_cast<size_t>(4 * nodes)) {
    const uint32_t i = pick(rng), j = pick(rng);
    if (i == j) continue;
    const bool same = example.labels[i] == example.labels[j];
    if (!same && unit(rng) > 0.1) continue;
    example.edges.emplace_back(i, j);
    features.push_back({1.0f, same ? 1.0f : 0.0f});
  }
  example.edge_features.resize(static_cast<Eigen::Index>(features.size()), 2);
  for (size_t e = 0; e < features.size(); ++e) {
    example.edge_features(static_cast<Eigen::Index>(e), 0) = features[e][0];
    example.edge_features(static_cast<Eigen::Index>(e), 1) = features[e][1];
  }
  return example;
}

TEST(LearnMaxMargin, SeparatesNoisyGroupsAndInferenceFindsTheMinCut) {
  std::mt19937 rng(21);
  std::vector<AssociativeExample> train;
  for (int s = 0; s < 3; ++s) train.push_back(RandomGroups(rng, 40, 2));
  MaxMarginOptions options;
  options.c = 100;
  absl::StatusOr<MaxMarginResult> learned = LearnMaxMargin(train, kTwo, options);
  ASSERT_TRUE(learned.ok()) << learned.status();
  EXPECT_EQ(learned->training_loss, 0.0);
  EXPECT_GE(learned->weights.edge.minCoeff(), 0.0f);

  // A fresh network small enough to enumerate: MAP inference is the exact
  // minimum of the learned energy and recovers the groups.
  const AssociativeExample test = RandomGroups(rng, 14, 2);
  const AssociativeEnergy energy =
      learned->weights.Energy(test.node_features, test.edges, test.edge_features);
  absl::StatusOr<ExpansionResult> map = MinimizeAssociative(energy);
  ASSERT_TRUE(map.ok());
  double best = std::numeric_limits<double>::infinity();
  for (const auto& y : AllLabelings(14, kTwo)) best = std::min(best, energy.Evaluate(y));
  EXPECT_NEAR(map->energy, best, 1e-4);
  EXPECT_EQ(map->labels, test.labels);
}

TEST(LearnMaxMargin, SeparatesThreeClasses) {
  std::mt19937 rng(4);
  std::vector<AssociativeExample> train;
  for (int s = 0; s < 2; ++s) train.push_back(RandomGroups(rng, 60, 3));
  MaxMarginOptions options;
  options.c = 100;
  absl::StatusOr<MaxMarginResult> learned = LearnMaxMargin(train, 3, options);
  ASSERT_TRUE(learned.ok()) << learned.status();
  EXPECT_EQ(learned->training_loss, 0.0);
  EXPECT_GE(learned->weights.edge.minCoeff(), 0.0f);
}

// Networks of uneven size finish their oracles in a different order on
// every thread count; the learned weights must not depend on it, bit for
// bit (dlib's threaded problem summed in finishing order: 2 and 3 threads
// gave weights that differed from 1 thread's, and from run to run).
TEST(LearnMaxMargin, WeightsDoNotDependOnTheThreadCount) {
  std::mt19937 rng(8);
  std::vector<AssociativeExample> train;
  for (int nodes : {300, 30, 120, 60, 240, 45, 180, 90}) {
    train.push_back(RandomGroups(rng, nodes, 3));
  }
  MaxMarginOptions options;
  options.c = 10;
  options.epsilon = 1e-5;
  std::vector<MaxMarginResult> results;
  for (int threads : {1, 2, 3, 1, 3}) {
    options.threads = threads;
    absl::StatusOr<MaxMarginResult> learned = LearnMaxMargin(train, 3, options);
    ASSERT_TRUE(learned.ok()) << learned.status();
    results.push_back(*std::move(learned));
  }
  ASSERT_GT(results[0].oracle_rounds, 5);
  for (size_t r = 1; r < results.size(); ++r) {
    EXPECT_EQ(results[r].oracle_rounds, results[0].oracle_rounds) << r;
    EXPECT_EQ(results[r].objective, results[0].objective) << r;
    EXPECT_EQ(Pack(results[r].weights), Pack(results[0].weights)) << r;
  }
}

TEST(LearnMaxMargin, RejectsBadOptionsAndInputs) {
  const std::vector<AssociativeExample> train = {TwoGroups()};
  for (double c : {0.0, -1.0}) {
    MaxMarginOptions options;
    options.c = c;
    absl::StatusOr<MaxMarginResult> result = LearnMaxMargin(train, kTwo, options);
    ASSERT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(result.status().message().find("c: "), std::string::npos) << result.status();
  }
  EXPECT_EQ(LearnMaxMargin({}, kTwo, {}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(LearnMaxMargin(train, 1, {}).status().code(), absl::StatusCode::kInvalidArgument);
  std::vector<AssociativeExample> bad = train;
  bad[0].edge_features(0, 0) = -1.0f;
  absl::StatusOr<MaxMarginResult> result = LearnMaxMargin(bad, kTwo, {});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("edge_features"), std::string::npos);
  bad = train;
  bad[0].labels[2] = 5;
  EXPECT_EQ(LearnMaxMargin(bad, kTwo, {}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(LearnMaxMargin, StopsWhenCancelled) {
  JobContext job;
  job.cancel.Cancel();
  EXPECT_EQ(LearnMaxMargin({TwoGroups()}, kTwo, {}, job).status().code(),
            absl::StatusCode::kCancelled);
}

TEST(LearnMaxMargin, ReportsProgress) {
  JobContext job;
  int reports = 0;
  double last = -1;
  job.progress = [&](std::string_view stage, double fraction, std::string_view) {
    EXPECT_EQ(stage, "max-margin");
    EXPECT_GE(fraction, last);
    last = fraction;
    ++reports;
  };
  ASSERT_TRUE(LearnMaxMargin({TwoGroups()}, kTwo, {}, job).ok());
  EXPECT_GT(reports, 1);
  EXPECT_EQ(last, 1.0);
}

}  // namespace
}  // namespace percept::learn
