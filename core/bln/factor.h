// Discrete factors and variable elimination for Network::Posterior.
// Internal to core/bln.
#pragma once

#include <vector>

#include "absl/status/statusor.h"
#include "core/bln/network.h"

namespace percept::bln {

// A function of some ground variables; `values` row-major over `vars`
// (last variable fastest), `cards` their domain sizes.
struct Factor {
  std::vector<int> vars;
  std::vector<int> cards;
  std::vector<double> values;
};

Factor Multiply(const Factor& a, const Factor& b);
Factor SumOut(const Factor& f, int var);

// The query and every observed node, with all their ancestors: the nodes
// whose factors matter for P(query | evidence) (the rest sum to one).
std::vector<int> RelevantNodes(const GroundNetwork& net, int query);

// The CPT of node i restricted to the observed values: a factor over its
// hidden variables among itself and its parents.
Factor NodeFactor(const GroundNetwork& net, int i, const std::vector<int>& cards,
                  const std::vector<double>& cpt);

// Sums out every variable but `query` (greedy min-size order), multiplies
// what remains and normalizes. INVALID_ARGUMENT when the evidence has
// probability zero.
absl::StatusOr<std::vector<double>> EliminateAllBut(std::vector<Factor> factors, int query,
                                                    int query_card);

}  // namespace percept::bln
