// MAP inference for pairwise MRFs by the LP relaxation over the local
// marginal polytope (rgbd-mrf paper, section III-D): minimize
//   sum_i sum_l theta_i(l) mu_i(l) + sum_(ij) sum_(l,l') theta_ij(l,l') mu_ij(l,l')
// subject to sum_l mu_i(l) = 1, sum_l' mu_ij(l,l') = mu_i(l),
// sum_l mu_ij(l,l') = mu_j(l'), mu >= 0, solved with COIN-OR Clp (dual
// simplex). Non-associative potentials are fine. mu_i are the per-node
// confidences phi_i(l); on trees (and wherever the relaxation is tight)
// they are integral and the rounded labeling is a MAP labeling.
//
// Before the LP, dead-end elimination (Desmet et al. 1992) drops label b of
// node i when another live label a has
//   theta_i(a) - theta_i(b) + sum_(edges ij) max_(c live at j) (theta_ij(a, c) - theta_ij(b, c)) <=
//   0,
// repeated until nothing changes. Moving a solution's mass from b to a
// (node and edge marginals alike) never raises the LP objective, so the
// reduced LP has the optimum of the full one and its solutions solve the
// full one; nodes left with one label are fixed and their edges fold into
// the neighbours' unaries. With the rgbd MRF's strong unaries most regions
// are fixed this way and Clp solves a few dozen nodes instead of ~1400.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"

namespace percept::rgbd {

struct PairwiseEnergy {
  int nodes = 0, labels = 0;
  std::vector<double> unary;               // nodes x labels, row-major.
  std::vector<std::pair<int, int>> edges;  // Node pairs (i != j).
  std::vector<double> pairwise;            // edges x labels x labels: [e][l_i][l_j].

  double Unary(int i, int l) const { return unary[static_cast<size_t>(i) * labels + l]; }
  double Pairwise(size_t e, int a, int b) const { return pairwise[(e * labels + a) * labels + b]; }
  // Energy of a full labeling (labels in [0, labels)).
  double Evaluate(const std::vector<int32_t>& x) const;
  absl::Status Validate() const;  // Sizes, indices, finite values.
};

struct LpOptions {
  bool eliminate_dominated = true;  // Dead-end elimination before the LP.
};

struct LpResult {
  std::vector<double> marginals;  // nodes x labels, each row sums to 1.
  std::vector<int32_t> labels;    // argmax of each row.
  double lower_bound = 0;         // LP optimum (<= the MAP energy).
  double energy = 0;              // Energy of `labels`.
  bool integral = false;          // Every marginal within 1e-6 of 0 or 1.
  int lp_nodes = 0;               // Nodes left to the LP after elimination.
};

// INVALID_ARGUMENT for an inconsistent energy; INTERNAL when Clp does not
// reach an optimum; CANCELLED when `cancel` fires before the solve.
absl::StatusOr<LpResult> SolveLpRelaxation(const PairwiseEnergy& energy,
                                           const CancelToken& cancel = {},
                                           const LpOptions& options = {});

}  // namespace percept::rgbd
