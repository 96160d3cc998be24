#include "core/bln/factor.h"

#include <algorithm>
#include <numeric>
#include <set>

namespace percept::bln {
namespace {

// Steps through every assignment of `cards` (last fastest).
bool Next(std::vector<int>& a, const std::vector<int>& cards) {
  for (int k = static_cast<int>(a.size()) - 1; k >= 0; --k) {
    if (++a[k] < cards[k]) return true;
    a[k] = 0;
  }
  return false;
}

// Index into a factor over `vars` of the assignment `a` of `all` vars.
size_t IndexOf(const Factor& f, const std::vector<int>& position, const std::vector<int>& a) {
  size_t index = 0;
  for (size_t k = 0; k < f.vars.size(); ++k) index = index * f.cards[k] + a[position[k]];
  return index;
}

std::vector<int> Positions(const Factor& f, const std::vector<int>& all) {
  std::vector<int> position;
  for (int v : f.vars)
    position.push_back(static_cast<int>(std::find(all.begin(), all.end(), v) - all.begin()));
  return position;
}

}  // namespace

Factor Multiply(const Factor& a, const Factor& b) {
  Factor out;
  out.vars = a.vars;
  out.cards = a.cards;
  for (size_t k = 0; k < b.vars.size(); ++k) {
    if (std::find(out.vars.begin(), out.vars.end(), b.vars[k]) == out.vars.end()) {
      out.vars.push_back(b.vars[k]);
      out.cards.push_back(b.cards[k]);
    }
  }
  const size_t size = std::accumulate(out.cards.begin(), out.cards.end(), size_t{1},
                                      [](size_t s, int c) { return s * c; });
  out.values.resize(size);
  const auto pa = Positions(a, out.vars), pb = Positions(b, out.vars);
  std::vector<int> assignment(out.vars.size(), 0);
  size_t i = 0;
  do {
    out.values[i++] = a.values[IndexOf(a, pa, assignment)] * b.values[IndexOf(b, pb, assignment)];
  } while (Next(assignment, out.cards));
  return out;
}

Factor SumOut(const Factor& f, int var) {
  Factor out;
  for (size_t k = 0; k < f.vars.size(); ++k) {
    if (f.vars[k] == var) continue;
    out.vars.push_back(f.vars[k]);
    out.cards.push_back(f.cards[k]);
  }
  const size_t size = std::accumulate(out.cards.begin(), out.cards.end(), size_t{1},
                                      [](size_t s, int c) { return s * c; });
  out.values.assign(size, 0.0);
  const auto po = Positions(out, f.vars);
  std::vector<int> assignment(f.vars.size(), 0);
  size_t i = 0;
  do {
    out.values[IndexOf(out, po, assignment)] += f.values[i++];
  } while (Next(assignment, f.cards));
  return out;
}

std::vector<int> RelevantNodes(const GroundNetwork& net, int query) {
  std::vector<char> keep(net.nodes.size(), 0);
  std::vector<int> stack{query};
  for (size_t i = 0; i < net.nodes.size(); ++i) {
    if (net.nodes[i].value >= 0) stack.push_back(static_cast<int>(i));
  }
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    if (keep[i]) continue;
    keep[i] = 1;
    for (int p : net.nodes[i].parents) stack.push_back(p);
  }
  std::vector<int> out;
  for (size_t i = 0; i < keep.size(); ++i) {
    if (keep[i]) out.push_back(static_cast<int>(i));
  }
  return out;
}

Factor NodeFactor(const GroundNetwork& net, int i, const std::vector<int>& cards,
                  const std::vector<double>& cpt) {
  const GroundNode& node = net.nodes[i];
  std::vector<int> family = node.parents;
  family.push_back(i);
  Factor f;
  for (int v : family) {
    if (net.nodes[v].value < 0 && std::find(f.vars.begin(), f.vars.end(), v) == f.vars.end()) {
      f.vars.push_back(v);
      f.cards.push_back(cards[v]);
    }
  }
  std::vector<int> assignment(f.vars.size(), 0);
  do {
    size_t index = 0;
    for (int v : family) {
      const auto it = std::find(f.vars.begin(), f.vars.end(), v);
      const int value = it == f.vars.end() ? net.nodes[v].value : assignment[it - f.vars.begin()];
      index = index * cards[v] + value;
    }
    f.values.push_back(cpt[index]);
  } while (Next(assignment, f.cards));
  return f;
}

absl::StatusOr<std::vector<double>> EliminateAllBut(std::vector<Factor> factors, int query,
                                                    int query_card) {
  // Constant factors (fully observed families) cannot change the
  // normalized posterior; dropping them also keeps products from underflowing.
  factors.erase(std::remove_if(factors.begin(), factors.end(),
                               [](const Factor& f) { return f.vars.empty(); }),
                factors.end());
  std::set<int> hidden;
  for (const Factor& f : factors) hidden.insert(f.vars.begin(), f.vars.end());
  hidden.erase(query);
  while (!hidden.empty()) {
    // The variable whose elimination makes the smallest product.
    int best = -1;
    size_t best_size = 0;
    for (int v : hidden) {
      std::set<int> scope;
      for (const Factor& f : factors) {
        if (std::find(f.vars.begin(), f.vars.end(), v) != f.vars.end())
          scope.insert(f.vars.begin(), f.vars.end());
      }
      if (best < 0 || scope.size() < best_size) best = v, best_size = scope.size();
    }
    Factor product{{}, {}, {1.0}};
    std::vector<Factor> rest;
    for (Factor& f : factors) {
      if (std::find(f.vars.begin(), f.vars.end(), best) != f.vars.end()) {
        product = Multiply(product, f);
      } else {
        rest.push_back(std::move(f));
      }
    }
    Factor summed = SumOut(product, best);
    const double scale = *std::max_element(summed.values.begin(), summed.values.end());
    if (scale > 0) {
      for (double& v : summed.values) v /= scale;
    }
    if (!summed.vars.empty() || scale == 0) rest.push_back(std::move(summed));
    factors = std::move(rest);
    hidden.erase(best);
  }
  Factor result{{query}, {query_card}, std::vector<double>(query_card, 1.0)};
  for (const Factor& f : factors) result = Multiply(result, f);
  // result.vars starts with query; later vars cannot exist (all eliminated).
  const double total = std::accumulate(result.values.begin(), result.values.end(), 0.0);
  if (!(total > 0)) return absl::InvalidArgumentError("the evidence has probability zero");
  std::vector<double> posterior(result.values.begin(), result.values.end());
  for (double& p : posterior) p /= total;
  return posterior;
}

}  // namespace percept::bln
