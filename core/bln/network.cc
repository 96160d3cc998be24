#include "core/bln/network.h"

#include <algorithm>
#include <functional>
#include <numeric>
#include <unordered_map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/bln/factor.h"

namespace percept::bln {
namespace {

struct PendingNode {
  std::string key;
  int function, fragment;
  std::vector<std::string> parent_keys;
};

// Calls `emit` for every binding of the fragment's variables to entities
// under which all preconditions hold.
class Binder {
 public:
  Binder(const Declarations& d, const Fragment& fr, const World& w) : d_(d), fr_(fr), w_(w) {
    ready_at_.resize(fr.conditions.size(), 0);
    for (size_t c = 0; c < fr.conditions.size(); ++c) {
      for (const auto& v : fr.conditions[c].vars) {
        const size_t k = std::find(fr.vars.begin(), fr.vars.end(), v) - fr.vars.begin();
        ready_at_[c] = std::max(ready_at_[c], k);
      }
    }
  }

  void Run(const std::function<void(const std::map<std::string, std::string>&)>& emit) {
    binding_.clear();
    Bind(0, emit);
  }

 private:
  std::vector<std::string> Args(const Term& t) const {
    std::vector<std::string> args;
    for (const auto& v : t.vars) args.push_back(binding_.at(v));
    return args;
  }

  bool Holds(size_t k) const {
    for (size_t c = 0; c < fr_.conditions.size(); ++c) {
      if (ready_at_[c] != k) continue;
      const Term& t = fr_.conditions[c];
      const auto it = w_.facts.find(d_.functions[t.function].name);
      if (it == w_.facts.end() || it->second.count(Args(t)) == 0) return false;
    }
    return true;
  }

  void Bind(size_t k, const std::function<void(const std::map<std::string, std::string>&)>& emit) {
    if (k == fr_.vars.size()) {
      emit(binding_);
      return;
    }
    const auto it = w_.entities.find(fr_.var_types[k]);
    if (it == w_.entities.end()) return;
    for (const auto& entity : it->second) {
      binding_[fr_.vars[k]] = entity;
      if (Holds(k)) Bind(k + 1, emit);
    }
    binding_.erase(fr_.vars[k]);
  }

  const Declarations& d_;
  const Fragment& fr_;
  const World& w_;
  std::vector<size_t> ready_at_;
  std::map<std::string, std::string> binding_;
};

std::string TermKey(const Declarations& d, const Term& t,
                    const std::map<std::string, std::string>& binding) {
  std::vector<std::string> args;
  for (const auto& v : t.vars) args.push_back(binding.at(v));
  return GroundKey(d.functions[t.function].name, args);
}

}  // namespace

std::string GroundKey(const std::string& function, const std::vector<std::string>& args) {
  return absl::StrCat(function, "(", absl::StrJoin(args, ","), ")");
}

int GroundNetwork::Find(const std::string& key) const {
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].key == key) return static_cast<int>(i);
  }
  return -1;
}

absl::StatusOr<Network> Network::Create(Declarations declarations, std::vector<std::string> classes,
                                        std::map<std::string, std::vector<std::string>> learned) {
  Network n;
  n.d_ = std::move(declarations);
  for (const Function& f : n.d_.functions) {
    std::vector<std::string> domain;
    if (!f.relation) {
      switch (f.domain) {
        case Function::Domain::kClasses:
          domain = classes;
          break;
        case Function::Domain::kLearned:
          domain = learned[f.name];
          break;
        default:
          domain = f.values;
      }
      if (domain.empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat("function ", f.name, ": empty domain (no classes or learned values)"));
      }
    }
    n.domains_.push_back(std::move(domain));
  }
  for (size_t k = 0; k < n.d_.fragments.size(); ++k) {
    const size_t size = n.CptSize(static_cast<int>(k));
    const double uniform =
        1.0 / static_cast<double>(n.domains_[n.d_.fragments[k].child.function].size());
    n.cpts_.emplace_back(size, uniform);
  }
  return n;
}

size_t Network::CptSize(int fragment) const {
  const Fragment& fr = d_.fragments[fragment];
  size_t size = domains_[fr.child.function].size();
  for (const Term& p : fr.parents) size *= domains_[p.function].size();
  return size;
}

absl::Status Network::SetCpt(int fragment, std::vector<double> table) {
  if (fragment < 0 || fragment >= static_cast<int>(cpts_.size()))
    return absl::InvalidArgumentError(absl::StrCat("no fragment ", fragment));
  if (table.size() != CptSize(fragment)) {
    return absl::InvalidArgumentError(absl::StrCat("fragment ", fragment, ": CPT has ",
                                                   table.size(), " entries, expected ",
                                                   CptSize(fragment)));
  }
  cpts_[fragment] = std::move(table);
  return absl::OkStatus();
}

absl::StatusOr<GroundNetwork> Network::Ground(const World& world) const {
  for (const auto& [type, names] : world.entities) {
    if (std::find(d_.types.begin(), d_.types.end(), type) == d_.types.end())
      return absl::InvalidArgumentError(absl::StrCat("world: unknown type '", type, "'"));
  }
  for (const auto& [relation, tuples] : world.facts) {
    const int f = d_.FindFunction(relation);
    if (f < 0 || !d_.functions[f].relation)
      return absl::InvalidArgumentError(absl::StrCat("world: '", relation, "' is not a relation"));
  }
  std::vector<PendingNode> pending;
  for (size_t k = 0; k < d_.fragments.size(); ++k) {
    const Fragment& fr = d_.fragments[k];
    Binder(d_, fr, world).Run([&](const std::map<std::string, std::string>& binding) {
      PendingNode p{TermKey(d_, fr.child, binding), fr.child.function, static_cast<int>(k), {}};
      for (const Term& t : fr.parents) p.parent_keys.push_back(TermKey(d_, t, binding));
      pending.push_back(std::move(p));
    });
  }
  GroundNetwork net;
  std::unordered_map<std::string, int> index;
  for (const PendingNode& p : pending) {
    if (!index.emplace(p.key, static_cast<int>(net.nodes.size())).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("ground variable ", p.key, " has more than one applicable fragment"));
    }
    GroundNode node;
    node.key = p.key;
    node.function = p.function;
    node.fragment = p.fragment;
    if (const auto it = world.evidence.find(p.key); it != world.evidence.end()) {
      const auto& domain = domains_[p.function];
      const auto v = std::find(domain.begin(), domain.end(), it->second);
      if (v != domain.end()) {
        node.value = static_cast<int>(v - domain.begin());
      } else if (d_.functions[p.function].domain != Function::Domain::kLearned) {
        return absl::InvalidArgumentError(
            absl::StrCat("evidence ", p.key, " = ", it->second, ": not in the domain"));
      }
    }
    net.nodes.push_back(std::move(node));
  }
  for (size_t i = 0; i < pending.size(); ++i) {
    for (const auto& key : pending[i].parent_keys) {
      const auto it = index.find(key);
      if (it == index.end()) {
        return absl::InvalidArgumentError(
            absl::StrCat("parent ", key, " of ", pending[i].key, " has no applicable fragment"));
      }
      net.nodes[i].parents.push_back(it->second);
    }
  }
  return net;
}

absl::Status Network::Learn(const std::vector<World>& worlds, double laplace,
                            const CancelToken& cancel) {
  if (!(laplace >= 0)) return absl::InvalidArgumentError("laplace: must be >= 0");
  std::vector<std::vector<double>> counts;
  for (size_t k = 0; k < d_.fragments.size(); ++k)
    counts.emplace_back(CptSize(static_cast<int>(k)), 0.0);
  for (const World& world : worlds) {
    if (cancel.Cancelled()) return absl::CancelledError("learning cancelled");
    auto net = Ground(world);
    if (!net.ok()) return net.status();
    for (const GroundNode& node : net->nodes) {
      if (node.value < 0) continue;
      size_t config = 0;
      bool observed = true;
      for (int p : node.parents) {
        const GroundNode& parent = net->nodes[p];
        observed = observed && parent.value >= 0;
        config = config * domains_[parent.function].size() + std::max(parent.value, 0);
      }
      if (!observed) continue;
      counts[node.fragment][config * domains_[node.function].size() + node.value] += 1;
    }
  }
  for (size_t k = 0; k < d_.fragments.size(); ++k) {
    const size_t card = domains_[d_.fragments[k].child.function].size();
    for (size_t row = 0; row < counts[k].size(); row += card) {
      const double total =
          std::accumulate(counts[k].begin() + row, counts[k].begin() + row + card, 0.0);
      for (size_t v = 0; v < card; ++v) {
        const double denominator = total + laplace * static_cast<double>(card);
        cpts_[k][row + v] =
            denominator > 0 ? (counts[k][row + v] + laplace) / denominator : 1.0 / card;
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<double>> Network::Posterior(const GroundNetwork& net, int query) const {
  if (query < 0 || query >= static_cast<int>(net.nodes.size()))
    return absl::InvalidArgumentError(absl::StrCat("no ground node ", query));
  std::vector<int> cards;
  for (const GroundNode& n : net.nodes)
    cards.push_back(static_cast<int>(domains_[n.function].size()));
  std::vector<Factor> factors;
  for (int i : RelevantNodes(net, query)) {
    factors.push_back(NodeFactor(net, i, cards, cpts_[net.nodes[i].fragment]));
  }
  return EliminateAllBut(std::move(factors), query, cards[query]);
}

}  // namespace percept::bln
