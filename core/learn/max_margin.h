// Max-margin learning of associative Markov networks (amn paper, section
// 2.1, equations 4-5; Taskar, Chatalbashev and Koller, ICML 2004).
//
// The score of a labeling y of one network is the log of equation (1)
// without Z:
//
//   S(y) = sum_i w_n^{y_i} . x_i + sum_{(i,j)} [y_i == y_j] w_e^{y_i} . x_ij
//        = w . Psi(x, y),
//
// with one node weight vector w_n^k and one edge weight vector w_e^k >= 0
// per class k and non-negative edge features x_ij (so every edge reward is
// >= 0 and inference stays a min-cut problem). Learning solves
//
//   min_w  1/2 |w|^2 + C / W * sum_s max_y [ L_s(y) + S_s(y) - S_s(y_s) ]
//   s.t.   w_e >= 0,
//
// where L_s(y) = sum_i weight_i [y_i != y^_i] is the (weighted) Hamming loss
// of network s against its hand labeling y^ and W the total node weight, so
// C multiplies the mean per-node structured hinge loss and its meaning does
// not depend on the size or number of networks. This is the margin-rescaled
// structural SVM whose compact dual Taskar et al. write as the QP (5); for
// two classes the two are the same problem, for more the QP's LP relaxation
// and the cutting-plane's expansion oracle both approximate it.
//
// Solver: dlib's structural_svm_problem (1-slack cutting planes, Joachims
// et al. 2009) with dlib's oca and the non-negativity constraint on w_e
// (oca's num_nonnegative). The networks' separation oracles run in
// parallel, each into its own slot, and the risk and subgradient sum them
// in network order: w is the same bit for bit on any number of threads
// (dlib's structural_svm_problem_threaded adds them in the order the
// threads finish, so its w, and every label of the learned model, changed
// with the thread count and from run to run). The separation oracle is loss-augmented
// inference: the Hamming loss is added to the node scores and the resulting
// associative energy minimized by alpha_expansion.h (exact for two classes;
// for more, the approximate oracle of Finley and Joachims, ICML 2008). Each
// network's last oracle labeling seeds its next expansion.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/learn/alpha_expansion.h"

namespace percept::learn {

// One hand-labeled network.
struct AssociativeExample {
  RowMatrixXf node_features;       // N x Dn (x_i; include a constant column for a bias).
  NodePairs edges;                 // E undirected edges.
  RowMatrixXf edge_features;       // E x De, all >= 0 (x_ij).
  std::vector<int32_t> labels;     // N labels in [0, K).
  std::vector<float> loss_weight;  // N weights >= 0 of the Hamming loss; empty: all 1.
};

// w = (w_n, w_e): the parameters of equations (2) and (3).
struct AssociativeWeights {
  Eigen::MatrixXf node;  // K x Dn, row k = w_n^k.
  Eigen::MatrixXf edge;  // K x De, row k = w_e^k, every entry >= 0.

  // The energy of alpha_expansion.h for one network: unary = -X_n w_n^T,
  // reward = X_e w_e^T. Shapes must match (not checked).
  AssociativeEnergy Energy(const RowMatrixXf& node_features, const NodePairs& edges,
                           const RowMatrixXf& edge_features) const;
};

struct MaxMarginOptions {
  double c = 1.0;            // C of equation (5), > 0.
  double epsilon = 1e-3;     // Stop when the risk is within epsilon of optimal (dlib), > 0.
  int max_iterations = 500;  // Cutting-plane iterations at most, in [1, 100000].
  int threads = 0;           // Oracle threads (no effect on w); 0: every hardware thread.
  ExpansionOptions expansion;

  absl::Status Validate() const;  // Names the first bad field.
};

struct MaxMarginResult {
  AssociativeWeights weights;
  double objective = 0;      // 1/2 |w|^2 + C R(w) at the solution (dlib's value).
  int oracle_rounds = 0;     // Loss-augmented inference passes over all networks.
  double training_loss = 0;  // Weighted Hamming loss of plain inference, / W.
};

// Learns w from hand-labeled networks with `num_classes` classes. Reports
// stage "max-margin" once per oracle round (fraction of max_iterations) and
// returns CANCELLED when job.cancel fires, INVALID_ARGUMENT for bad options,
// shapes, labels, negative edge features or weights.
absl::StatusOr<MaxMarginResult> LearnMaxMargin(const std::vector<AssociativeExample>& examples,
                                               int num_classes, const MaxMarginOptions& options,
                                               const JobContext& job = {});

// Psi(x, y) of one network in the layout of the learner's weight vector:
// first w_e (K x De, row-major: class k's block at k * De), then w_n
// (K x Dn, class k's block at K * De + k * Dn), so that S(y) = w . Psi and
// the first K * De entries are the non-negative ones. For tests and tools.
Eigen::VectorXd JointFeature(const AssociativeExample& example, const std::vector<int32_t>& labels,
                             int num_classes);

}  // namespace percept::learn
