#include "core/learn/max_margin.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

#include <dlib/optimization.h>
#include <dlib/svm.h>

#include "absl/strings/str_cat.h"
#include "core/base/parallel.h"

namespace percept::learn {
namespace {

using Vector = dlib::matrix<double, 0, 1>;

struct Layout {
  int classes = 0;
  Eigen::Index node_dim = 0, edge_dim = 0;
  long size() const { return classes * (node_dim + edge_dim); }
  long edge_offset(int k) const { return k * edge_dim; }
  long node_offset(int k) const { return classes * edge_dim + k * node_dim; }
};

AssociativeWeights Unpack(const Vector& w, const Layout& layout) {
  AssociativeWeights weights;
  weights.node.resize(layout.classes, layout.node_dim);
  weights.edge.resize(layout.classes, layout.edge_dim);
  for (int k = 0; k < layout.classes; ++k) {
    for (Eigen::Index d = 0; d < layout.edge_dim; ++d) {
      weights.edge(k, d) = static_cast<float>(std::max(0.0, w(layout.edge_offset(k) + d)));
    }
    for (Eigen::Index d = 0; d < layout.node_dim; ++d) {
      weights.node(k, d) = static_cast<float>(w(layout.node_offset(k) + d));
    }
  }
  return weights;
}

void AddJointFeature(const AssociativeExample& example, const std::vector<int32_t>& y,
                     const Layout& layout, double scale, Vector* psi) {
  psi->set_size(layout.size());
  *psi = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    const long base = layout.node_offset(y[i]);
    const auto row = example.node_features.row(static_cast<Eigen::Index>(i));
    for (Eigen::Index d = 0; d < layout.node_dim; ++d) (*psi)(base + d) += row[d];
  }
  for (size_t e = 0; e < example.edges.size(); ++e) {
    const auto [i, j] = example.edges[e];
    if (y[i] != y[j]) continue;
    const long base = layout.edge_offset(y[i]);
    const auto row = example.edge_features.row(static_cast<Eigen::Index>(e));
    for (Eigen::Index d = 0; d < layout.edge_dim; ++d) (*psi)(base + d) += row[d];
  }
  *psi *= scale;
}

double HammingLoss(const AssociativeExample& example, const std::vector<int32_t>& y) {
  double loss = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    if (y[i] != example.labels[i])
      loss += example.loss_weight.empty() ? 1.0 : example.loss_weight[i];
  }
  return loss;
}

double TotalWeight(const AssociativeExample& example) {
  if (example.loss_weight.empty()) return static_cast<double>(example.labels.size());
  double total = 0;
  for (float w : example.loss_weight) total += w;
  return total;
}

class Problem : public dlib::structural_svm_problem<Vector> {
 public:
  Problem(const std::vector<AssociativeExample>& examples, const Layout& layout, double scale,
          const MaxMarginOptions& options, const JobContext& job, int threads)
      : examples_(examples),
        layout_(layout),
        scale_(scale),
        options_(options),
        job_(job),
        threads_(threads),
        last_(examples.size()) {}

  long get_num_dimensions() const override { return layout_.size(); }
  long get_num_samples() const override { return static_cast<long>(examples_.size()); }

  void get_truth_joint_feature_vector(long idx, Vector& psi) const override {
    const AssociativeExample& example = examples_[static_cast<size_t>(idx)];
    AddJointFeature(example, example.labels, layout_, scale_, &psi);
  }

  void separation_oracle(const long idx, const Vector& w, double& loss,
                         Vector& psi) const override {
    const AssociativeExample& example = examples_[static_cast<size_t>(idx)];
    if (idx == 0) Report();
    if (job_.cancel.Cancelled()) {
      // The truth has zero risk: the solver sees a zero gap and stops.
      cancelled_ = true;
      loss = 0;
      get_truth_joint_feature_vector(idx, psi);
      return;
    }
    const AssociativeWeights weights = Unpack(w, layout_);
    AssociativeEnergy energy =
        weights.Energy(example.node_features, example.edges, example.edge_features);
    for (size_t i = 0; i < example.labels.size(); ++i) {
      const float margin = example.loss_weight.empty() ? 1.0f : example.loss_weight[i];
      auto row = energy.unary.row(static_cast<Eigen::Index>(i));
      row.array() -= margin;
      row[example.labels[i]] += margin;
    }
    std::vector<int32_t>& seed = last_[static_cast<size_t>(idx)];
    absl::StatusOr<ExpansionResult> result =
        MinimizeAssociative(energy, options_.expansion, {}, seed);
    if (!result.ok()) {
      // Shapes were validated up front; fall back to the truth (zero risk).
      std::lock_guard<std::mutex> lock(error_mutex_);
      error_ = result.status();
      loss = 0;
      get_truth_joint_feature_vector(idx, psi);
      return;
    }
    seed = result->labels;
    loss = scale_ * HammingLoss(example, result->labels);
    AddJointFeature(example, result->labels, layout_, scale_, &psi);
  }

  bool cancelled() const { return cancelled_; }
  int rounds() const { return rounds_; }
  absl::Status error() const {
    std::lock_guard<std::mutex> lock(error_mutex_);
    return error_;
  }

 private:
  // The oracles run in parallel into per-network slots; the sums are taken
  // in network order, so w does not depend on the thread count.
  void call_separation_oracle_on_all_samples(const Vector& w, Vector& subgradient,
                                             double& total_loss) const override {
    const size_t n = examples_.size();
    std::vector<double> losses(n);
    std::vector<Vector> psis(n);
    ForEachIndex(
        n, [&](size_t i) { separation_oracle_cached(static_cast<long>(i), w, losses[i], psis[i]); },
        threads_);
    for (size_t i = 0; i < n; ++i) {
      total_loss += losses[i];
      subgradient += psis[i];
    }
  }

  void Report() const {
    const int round = ++rounds_;
    job_.Report("max-margin", std::min(1.0, static_cast<double>(round) / options_.max_iterations),
                absl::StrCat("oracle round ", round));
  }

  const std::vector<AssociativeExample>& examples_;
  Layout layout_;
  double scale_;
  MaxMarginOptions options_;
  const JobContext& job_;
  int threads_;
  mutable std::vector<std::vector<int32_t>> last_;  // Each index is used by one thread at a time.
  mutable std::atomic<bool> cancelled_{false};
  mutable std::atomic<int> rounds_{0};
  mutable std::mutex error_mutex_;
  mutable absl::Status error_;
};

absl::Status CheckExample(const AssociativeExample& example, size_t index, const Layout& layout) {
  const std::string name = absl::StrCat("examples[", index, "]");
  const size_t n = example.labels.size();
  if (example.node_features.rows() != static_cast<Eigen::Index>(n) ||
      example.node_features.cols() != layout.node_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ".node_features: ", example.node_features.rows(), " x ",
                     example.node_features.cols(), ", expected ", n, " x ", layout.node_dim));
  }
  if (example.edge_features.rows() != static_cast<Eigen::Index>(example.edges.size()) ||
      example.edge_features.cols() != layout.edge_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ".edge_features: ", example.edge_features.rows(), " x ", example.edge_features.cols(),
        ", expected ", example.edges.size(), " x ", layout.edge_dim));
  }
  if (!example.node_features.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(name, ".node_features: non-finite value"));
  }
  if (!example.edge_features.allFinite() ||
      (example.edge_features.size() > 0 && example.edge_features.minCoeff() < 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ".edge_features: every value must be finite and >= 0"));
  }
  for (size_t i = 0; i < n; ++i) {
    if (example.labels[i] < 0 || example.labels[i] >= layout.classes) {
      return absl::InvalidArgumentError(absl::StrCat(name, ".labels[", i, "] = ", example.labels[i],
                                                     " is outside [0, ", layout.classes, ")"));
    }
  }
  if (!example.loss_weight.empty()) {
    if (example.loss_weight.size() != n) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ".loss_weight: ", example.loss_weight.size(), " for ", n, " nodes"));
    }
    for (float w : example.loss_weight) {
      if (!(w >= 0 && std::isfinite(w))) {
        return absl::InvalidArgumentError(
            absl::StrCat(name, ".loss_weight: every weight must be finite and >= 0"));
      }
    }
  }
  for (size_t e = 0; e < example.edges.size(); ++e) {
    const auto [i, j] = example.edges[e];
    if (i >= n || j >= n || i == j) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ".edges[", e, "] = (", i, ", ", j, ") with ", n, " nodes"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

AssociativeEnergy AssociativeWeights::Energy(const RowMatrixXf& node_features,
                                             const NodePairs& edges,
                                             const RowMatrixXf& edge_features) const {
  AssociativeEnergy energy;
  energy.unary = -(node_features * node.transpose());
  energy.edges = edges;
  energy.reward = (edge_features * edge.transpose()).cwiseMax(0.0f);
  return energy;
}

absl::Status MaxMarginOptions::Validate() const {
  if (!(c > 0 && std::isfinite(c))) {
    return absl::InvalidArgumentError(absl::StrCat("c: ", c, " must be finite and > 0"));
  }
  if (!(epsilon > 0 && std::isfinite(epsilon))) {
    return absl::InvalidArgumentError(absl::StrCat("epsilon: ", epsilon, " must be > 0"));
  }
  if (max_iterations < 1 || max_iterations > 100000) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_iterations: ", max_iterations, " is outside [1, 100000]"));
  }
  if (threads < 0 || threads > 1024) {
    return absl::InvalidArgumentError(absl::StrCat("threads: ", threads, " is outside [0, 1024]"));
  }
  return expansion.Validate();
}

Eigen::VectorXd JointFeature(const AssociativeExample& example, const std::vector<int32_t>& labels,
                             int num_classes) {
  const Layout layout{num_classes, example.node_features.cols(), example.edge_features.cols()};
  Vector psi;
  AddJointFeature(example, labels, layout, 1.0, &psi);
  return Eigen::Map<const Eigen::VectorXd>(&psi(0), psi.size());
}

absl::StatusOr<MaxMarginResult> LearnMaxMargin(const std::vector<AssociativeExample>& examples,
                                               int num_classes, const MaxMarginOptions& options,
                                               const JobContext& job) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  if (num_classes < 2) {
    return absl::InvalidArgumentError(absl::StrCat("num_classes: ", num_classes, " (need >= 2)"));
  }
  if (examples.empty()) return absl::InvalidArgumentError("examples: no training networks");
  const Layout layout{num_classes, examples[0].node_features.cols(),
                      examples[0].edge_features.cols()};
  if (layout.node_dim == 0) return absl::InvalidArgumentError("node_features: no columns");
  double total_weight = 0;
  for (size_t s = 0; s < examples.size(); ++s) {
    if (absl::Status status = CheckExample(examples[s], s, layout); !status.ok()) return status;
    total_weight += TotalWeight(examples[s]);
  }
  if (!(total_weight > 0)) return absl::InvalidArgumentError("examples: no node with weight > 0");

  const double scale = static_cast<double>(examples.size()) / total_weight;
  Problem problem(examples, layout, scale, options, job, options.threads);
  problem.set_c(options.c);
  problem.set_epsilon(options.epsilon);
  problem.set_max_iterations(static_cast<unsigned long>(options.max_iterations));
  Vector w(layout.size());
  w = 0;
  MaxMarginResult result;
  try {
    dlib::oca solver;
    result.objective =
        solver(problem, w, static_cast<unsigned long>(num_classes * layout.edge_dim));
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("structural SVM failed: ", e.what()));
  }
  if (problem.cancelled() || job.cancel.Cancelled()) {
    return absl::CancelledError("training cancelled");
  }
  if (absl::Status status = problem.error(); !status.ok()) return status;
  result.weights = Unpack(w, layout);
  result.oracle_rounds = problem.rounds();

  double loss = 0;
  for (const AssociativeExample& example : examples) {
    const AssociativeEnergy energy =
        result.weights.Energy(example.node_features, example.edges, example.edge_features);
    absl::StatusOr<ExpansionResult> map = MinimizeAssociative(energy, options.expansion);
    if (!map.ok()) return map.status();
    loss += HammingLoss(example, map->labels);
  }
  result.training_loss = loss / total_weight;
  job.Report("max-margin", 1.0, absl::StrCat(result.oracle_rounds, " oracle rounds"));
  return result;
}

}  // namespace percept::learn
