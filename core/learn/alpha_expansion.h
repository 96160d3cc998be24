// MAP inference in associative Markov networks (amn paper, section 2.1,
// equation 6; Taskar et al. 2004): minimize
//
//   E(y) = sum_i unary(i, y_i) - sum_{e = (i, j)} reward(e, y_i) [y_i == y_j]
//
// over labelings y in {0..K-1}^N, with reward >= 0 (the associative
// constraint w_e >= 0 on non-negative edge features). This is minus the log
// of equation (1) without Z: unary(i, k) = -w_n^k . x_i (equation 2) and
// reward(e, k) = w_e^k . x_ij (equation 3).
//
// K = 2: one exact min-cut. K > 2: alpha-expansion (Boykov, Veksler and
// Zabih, PAMI 2001) on min_cut.h; every expansion move of an associative
// energy is submodular, so each move is an exact min-cut, the energy never
// increases, and the local optimum is within a factor 2 of the global one
// for Potts-type energies. Each cycle tries every label once; it stops after
// a cycle without improvement or after max_cycles.
//
// Before any cut, a node is fixed to its unary argmin a when for every other
// label b, unary(b) - unary(a) exceeds the sum of reward(., b) over its
// edges: moving it from b to a alone always lowers the energy, so it has
// label a in every minimizer and in every optimal expansion move. The cuts then run on the
// remaining nodes only, with the edges to fixed nodes folded into their costs; results are the
// same, and on confident data most nodes are fixed.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"

namespace percept::learn {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using NodePairs = std::vector<std::pair<uint32_t, uint32_t>>;

struct AssociativeEnergy {
  RowMatrixXf unary;   // N x K costs (any finite value).
  NodePairs edges;     // E undirected edges (i != j, both < N).
  RowMatrixXf reward;  // E x K, >= 0: the gain of an edge whose ends share label k.

  int num_labels() const { return static_cast<int>(unary.cols()); }
  size_t num_nodes() const { return static_cast<size_t>(unary.rows()); }
  // INVALID_ARGUMENT naming the first bad entry (shape, index, NaN, reward < 0).
  absl::Status Validate() const;
  // E(y) for labels in [0, K).
  double Evaluate(const std::vector<int32_t>& labels) const;
};

struct ExpansionOptions {
  int max_cycles = 5;  // Cycles over all labels at most, in [1, 1000].
  absl::Status Validate() const;
};

struct ExpansionResult {
  std::vector<int32_t> labels;
  double energy = 0;
  int cycles = 0;          // Cycles run (1 for K = 2; 0 when every node was fixed).
  bool exact = false;      // True for K <= 2: the global minimum.
  size_t fixed_nodes = 0;  // Nodes fixed by the margin test above.
};

// Minimizes a valid energy. `initial` (size N, labels in [0, K)) seeds the
// expansion; empty means the per-node argmin of the unary. Polls `cancel`
// between moves (CANCELLED). O(cycles x K x max-flow on N + 2 nodes).
absl::StatusOr<ExpansionResult> MinimizeAssociative(const AssociativeEnergy& energy,
                                                    const ExpansionOptions& options = {},
                                                    const CancelToken& cancel = {},
                                                    const std::vector<int32_t>& initial = {});

}  // namespace percept::learn
