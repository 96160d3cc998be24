// Pairwise conditional random fields over neighbouring regions (kitchen CRF
// paper, section VI, equations (6)-(8)): for items i with feature vectors
// x_i (standardized, with a constant 1 appended) and labels y_i in [0, L),
//
//   log psi_i(y_i)          = lambda^{y_i} . x_i                      (7)
//   log psi_ij(y_i, y_j)    = [y_i = y_j] lambda_e^{y_i} . (x_i o x_j)  (8)
//
// (o: the element-wise product), p(y | x) proportional to their product (6).
// Learning maximizes the pseudo-likelihood (each label given its neighbours'
// true labels) with an L2 penalty by L-BFGS (dlib's find_min with
// lbfgs_search_strategy). Inference: exact enumeration on connected
// components with at most max_exact_states joint states, loopy belief
// propagation (sum-product) otherwise; the labels are the argmax of the
// marginals, the confidence their value.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "percept/v1/model.pb.h"

namespace percept::kitchen {

// One graph: items, their raw features (all the same length) and edges.
struct CrfGraph {
  std::vector<std::vector<double>> features;
  std::vector<std::pair<int, int>> edges;  // i < j, no duplicates.
  std::vector<int> labels;                 // Training: per item in [0, L) or -1 (ignored).
};

struct CrfOptions {
  double l2 = 0.1;           // Weight of the L2 penalty on all weights, >= 0.
  int max_iterations = 500;  // L-BFGS iterations.
  double tolerance = 1e-7;   // Relative objective change that stops L-BFGS.
  int max_exact_states = 1 << 16;
  int bp_iterations = 50;
  double bp_damping = 0.5;  // In [0, 1).
  absl::Status Validate() const;
};

class Crf {
 public:
  Crf() = default;
  Crf(std::vector<std::string> labels, int features);

  int num_labels() const { return static_cast<int>(labels_.size()); }
  int num_features() const { return features_; }
  const std::vector<std::string>& labels() const { return labels_; }
  // Weights: node L x (F+1), then edge L x (F+1).
  const std::vector<double>& weights() const { return weights_; }
  void set_weights(std::vector<double> w) { weights_ = std::move(w); }
  // Standardization of the raw features (learned from the training items).
  void set_scaling(std::vector<double> mean, std::vector<double> scale);
  std::vector<double> Scaled(const std::vector<double>& raw) const;

  // Learns the scaling and the weights from graphs (labels -1 ignored).
  // INVALID_ARGUMENT when no item is labeled or feature lengths differ.
  static absl::StatusOr<Crf> Train(std::vector<std::string> labels,
                                   const std::vector<CrfGraph>& graphs, const CrfOptions& options,
                                   const CancelToken& cancel = {});

  // Mean negative log pseudo-likelihood per labeled item plus penalty and its gradient, at
  // `weights`, over scaled graphs (exposed for the gradient test).
  double Objective(const std::vector<CrfGraph>& scaled, const std::vector<double>& weights,
                   double l2, std::vector<double>* gradient) const;

  struct Result {
    std::vector<int> labels;
    std::vector<double> confidence;
    std::vector<std::vector<double>> marginals;
    bool exact = true;  // False when loopy BP ran on some component.
  };
  // Inference on a graph of raw features.
  absl::StatusOr<Result> Infer(const CrfGraph& graph, const CrfOptions& options) const;

  void ToProto(v1::KitchenCrf* proto) const;
  static absl::StatusOr<Crf> FromProto(const v1::KitchenCrf& proto);

 private:
  double Node(const std::vector<double>& x, int label, const std::vector<double>& w) const;
  double Edge(const std::vector<double>& xi, const std::vector<double>& xj, int label,
              const std::vector<double>& w) const;

  std::vector<std::string> labels_;
  int features_ = 0;
  std::vector<double> weights_;
  std::vector<double> mean_, scale_;
};

}  // namespace percept::kitchen
