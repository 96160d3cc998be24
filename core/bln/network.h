// A Bayesian logic network (bln paper, section VII): declarations plus a
// domain per function and a conditional probability table per fragment.
// For a world (typed entities, relation facts, observed function values)
// it grounds the auxiliary Bayesian network B_E, learns every CPT by
// counting over fully observed worlds with Laplace smoothing (generative
// learning), and answers P(query(O) | evidence) exactly by variable
// elimination (equation 2). Inference cost: exponential in the induced
// width of the hidden part only; with every feature observed it is linear
// in the evidence.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/bln/declarations.h"

namespace percept::bln {

// A concrete set of entities E with what is known about them. Ground
// variables are named "function(arg1,arg2)" without spaces (GroundKey).
struct World {
  std::map<std::string, std::vector<std::string>> entities;         // Type -> names, in order.
  std::map<std::string, std::set<std::vector<std::string>>> facts;  // Relation -> true tuples.
  std::map<std::string, std::string> evidence;  // Ground variable -> observed value.
};
std::string GroundKey(const std::string& function, const std::vector<std::string>& args);

struct GroundNode {
  std::string key;
  int function = -1;
  int fragment = -1;         // The fragment giving its CPT.
  std::vector<int> parents;  // Node indices, in the fragment's parent order.
  int value = -1;            // Observed value index, -1 hidden.
};

struct GroundNetwork {
  std::vector<GroundNode> nodes;
  int Find(const std::string& key) const;  // -1 when absent.
};

class Network {
 public:
  // `classes`: the domain of functions declared `: classes`; `learned`:
  // domains of `learned` functions (function name -> values).
  static absl::StatusOr<Network> Create(Declarations declarations, std::vector<std::string> classes,
                                        std::map<std::string, std::vector<std::string>> learned);

  const Declarations& declarations() const { return d_; }
  const std::vector<std::string>& Domain(int function) const { return domains_[function]; }
  // CPT of fragment f: one row per parent configuration (last parent
  // fastest), each a distribution over the child's domain.
  const std::vector<double>& Cpt(int fragment) const { return cpts_[fragment]; }
  absl::Status SetCpt(int fragment, std::vector<double> table);
  size_t CptSize(int fragment) const;

  // Grounds `world`. Errors: an unknown entity type or relation, a ground
  // variable with two applicable fragments, a parent without a fragment.
  // Observed values outside a `learned` domain are dropped (hidden); outside
  // other domains they are errors.
  absl::StatusOr<GroundNetwork> Ground(const World& world) const;

  // Sets every CPT to relative frequencies over the worlds' ground nodes
  // whose value and parents' values are all observed, plus `laplace`
  // pseudo-counts per cell.
  absl::Status Learn(const std::vector<World>& worlds, double laplace, const CancelToken& cancel);

  // P(node | evidence) over its domain, by variable elimination on the part
  // of the network relevant to the node (its and the evidence's ancestors).
  absl::StatusOr<std::vector<double>> Posterior(const GroundNetwork& network, int node) const;

 private:
  Declarations d_;
  std::vector<std::vector<std::string>> domains_;  // Per function; empty for relations.
  std::vector<std::vector<double>> cpts_;          // Per fragment.
};

}  // namespace percept::bln
