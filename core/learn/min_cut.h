// Minimum s-t cuts and exact minimization of binary submodular pairwise
// energies: the building block of alpha-expansion (alpha_expansion.h) and
// the exact inference of two-class associative Markov networks (amn paper,
// section 2.1, equation 6).
//
// The max-flow is Boost.Graph's boykov_kolmogorov_max_flow (Boykov and
// Kolmogorov, PAMI 2004) on a compressed sparse row graph; binary energies
// become graphs by the construction of Kolmogorov and Zabih (PAMI 2004).
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"

namespace percept::learn {

// An s-t graph over `num_nodes` inner nodes and a fixed list of node pairs,
// built once and solved many times with new capacities (alpha-expansion
// solves one cut per label and cycle on the same graph). Not thread-safe;
// use one per thread.
class MinCutGraph {
 public:
  MinCutGraph(uint32_t num_nodes, const std::vector<std::pair<uint32_t, uint32_t>>& pairs);
  ~MinCutGraph();
  MinCutGraph(MinCutGraph&&) noexcept;
  MinCutGraph& operator=(MinCutGraph&&) noexcept;

  uint32_t num_nodes() const;
  size_t num_pairs() const;

  // Capacities, all >= 0 and finite (checked by the caller):
  //   source[i]  arc s -> i, cut when node i ends on the sink side;
  //   sink[i]    arc i -> t, cut when node i ends on the source side;
  //   forward[p] arc i -> j of pair p = (i, j), cut when i is on the source
  //              side and j on the sink side; backward[p] arc j -> i.
  // Returns the cut's capacity (the max-flow) and sets (*on_sink_side)[i]
  // to 1 for the nodes not reachable from s in the residual graph.
  double Solve(const std::vector<double>& source, const std::vector<double>& sink,
               const std::vector<double>& forward, const std::vector<double>& backward,
               std::vector<uint8_t>* on_sink_side);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// E(x) = e00 [x_i = 0, x_j = 0] + e01 [0, 1] + e10 [1, 0] + e11 [1, 1].
struct BinaryPairTerm {
  uint32_t i = 0, j = 0;
  double e00 = 0, e01 = 0, e10 = 0, e11 = 0;
};

// E(x) = sum_i cost[i][x_i] + sum_p E_p(x_i, x_j) over x in {0, 1}^n.
// Every pair term must be submodular, e00 + e11 <= e01 + e10 (associative
// terms always are); then min-cut minimizes E exactly.
struct BinaryEnergy {
  std::vector<double> cost0, cost1;  // One per node.
  std::vector<BinaryPairTerm> pairs;

  // INVALID_ARGUMENT naming the first bad term: sizes, a node index out of
  // range, i == j, a non-finite value or a non-submodular pair.
  absl::Status Validate() const;
  double Evaluate(const std::vector<uint8_t>& x) const;
};

struct BinaryMinimum {
  std::vector<uint8_t> x;  // The minimizer, one 0/1 per node.
  double energy = 0;       // E(x).
};

// The exact minimum of a valid binary submodular energy; O(max-flow).
absl::StatusOr<BinaryMinimum> MinimizeBinary(const BinaryEnergy& energy);

}  // namespace percept::learn
