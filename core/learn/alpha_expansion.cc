#include "core/learn/alpha_expansion.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include "absl/strings/str_cat.h"
#include "core/learn/min_cut.h"

namespace percept::learn {
namespace {

// Capacities of one binary cut over all nodes, before Solve's normalization.
struct Cut {
  std::vector<double> keep, take;  // Cost of x_i = 0 (sink arc) and x_i = 1 (source arc).
  std::vector<double> forward, backward;
  std::vector<uint8_t> x;

  Cut(size_t nodes, size_t edges)
      : keep(nodes), take(nodes), forward(edges), backward(edges, 0.0) {}
};

std::vector<int32_t> UnaryArgmin(const RowMatrixXf& unary) {
  std::vector<int32_t> labels(static_cast<size_t>(unary.rows()));
  for (Eigen::Index i = 0; i < unary.rows(); ++i) {
    Eigen::Index best = 0;
    unary.row(i).minCoeff(&best);
    labels[static_cast<size_t>(i)] = static_cast<int32_t>(best);
  }
  return labels;
}

// Two labels: x_i = y_i, pair terms e00 = -r0, e11 = -r1, e01 = e10 = 0.
void FillBinary(const AssociativeEnergy& energy, Cut* cut) {
  for (size_t i = 0; i < energy.num_nodes(); ++i) {
    cut->keep[i] = energy.unary(static_cast<Eigen::Index>(i), 0);
    cut->take[i] = energy.unary(static_cast<Eigen::Index>(i), 1);
  }
  for (size_t e = 0; e < energy.edges.size(); ++e) {
    const auto [i, j] = energy.edges[e];
    const double r0 = energy.reward(static_cast<Eigen::Index>(e), 0);
    const double r1 = energy.reward(static_cast<Eigen::Index>(e), 1);
    cut->take[i] += r0;
    cut->take[j] -= r1;
    cut->forward[e] = r0 + r1;
  }
}

// Expansion of `alpha`: x_i = 1 moves node i to alpha. With a = y_i,
// b = y_j both != alpha the pair is A = -r(a)[a == b], B = C = 0,
// D = -r(alpha); a node already at alpha is fixed and folds its edges
// into its neighbours' costs.
void FillExpansion(const AssociativeEnergy& energy, const std::vector<int32_t>& y, int alpha,
                   Cut* cut) {
  for (size_t i = 0; i < energy.num_nodes(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    if (y[i] == alpha) {
      cut->keep[i] = cut->take[i] = 0;
    } else {
      cut->keep[i] = energy.unary(row, y[i]);
      cut->take[i] = energy.unary(row, alpha);
    }
  }
  for (size_t e = 0; e < energy.edges.size(); ++e) {
    const auto [i, j] = energy.edges[e];
    const auto row = static_cast<Eigen::Index>(e);
    const int a = y[i], b = y[j];
    cut->forward[e] = 0;
    if (a == alpha && b == alpha) continue;
    const double d = -energy.reward(row, alpha);
    if (a == alpha) {
      cut->take[j] += d;
    } else if (b == alpha) {
      cut->take[i] += d;
    } else {
      const double a_term = a == b ? -energy.reward(row, a) : 0.0;
      cut->take[i] -= a_term;
      cut->take[j] += d;
      cut->forward[e] = -a_term - d;
    }
  }
}

struct Persistency {
  std::vector<int32_t> label;  // The fixed label, or -1 for a free node.
  size_t count = 0;
};

// Node i with unary argmin a is fixed when, for every other label b,
// unary(i, b) - unary(i, a) > sum of reward(e, b) over its edges: then
// moving i from b to a lowers the energy whatever its neighbours hold.
Persistency FindPersistent(const AssociativeEnergy& energy) {
  const size_t n = energy.num_nodes();
  RowMatrixXf reach = RowMatrixXf::Zero(energy.unary.rows(), energy.unary.cols());
  for (size_t e = 0; e < energy.edges.size(); ++e) {
    const auto row = energy.reward.row(static_cast<Eigen::Index>(e));
    reach.row(energy.edges[e].first) += row;
    reach.row(energy.edges[e].second) += row;
  }
  Persistency result;
  result.label.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    Eigen::Index best = 0;
    const float low = energy.unary.row(r).minCoeff(&best);
    bool dominant = true;
    for (Eigen::Index k = 0; k < energy.unary.cols() && dominant; ++k) {
      dominant = k == best || energy.unary(r, k) - low > reach(r, k);
    }
    if (dominant) {
      result.label[i] = static_cast<int32_t>(best);
      ++result.count;
    }
  }
  return result;
}

// The energy of the free nodes: edges to fixed nodes fold into the unary.
struct FreePart {
  AssociativeEnergy energy;
  std::vector<uint32_t> node;   // Free index -> node.
  std::vector<int32_t> labels;  // Free index -> current label.
};

FreePart Restrict(const AssociativeEnergy& energy, const Persistency& fixed,
                  const std::vector<int32_t>& labels) {
  FreePart part;
  std::vector<uint32_t> index(energy.num_nodes(), UINT32_MAX);
  for (size_t i = 0; i < energy.num_nodes(); ++i) {
    if (fixed.label[i] >= 0) continue;
    index[i] = static_cast<uint32_t>(part.node.size());
    part.node.push_back(static_cast<uint32_t>(i));
    part.labels.push_back(labels[i]);
  }
  part.energy.unary.resize(static_cast<Eigen::Index>(part.node.size()), energy.num_labels());
  for (size_t f = 0; f < part.node.size(); ++f) {
    part.energy.unary.row(static_cast<Eigen::Index>(f)) = energy.unary.row(part.node[f]);
  }
  std::vector<size_t> kept;
  for (size_t e = 0; e < energy.edges.size(); ++e) {
    const auto [i, j] = energy.edges[e];
    const auto r = static_cast<Eigen::Index>(e);
    if (index[i] != UINT32_MAX && index[j] != UINT32_MAX) {
      kept.push_back(e);
    } else if (index[i] != UINT32_MAX) {
      part.energy.unary(index[i], fixed.label[j]) -= energy.reward(r, fixed.label[j]);
    } else if (index[j] != UINT32_MAX) {
      part.energy.unary(index[j], fixed.label[i]) -= energy.reward(r, fixed.label[i]);
    }
  }
  part.energy.edges.reserve(kept.size());
  part.energy.reward.resize(static_cast<Eigen::Index>(kept.size()), energy.num_labels());
  for (size_t m = 0; m < kept.size(); ++m) {
    const auto [i, j] = energy.edges[kept[m]];
    part.energy.edges.emplace_back(index[i], index[j]);
    part.energy.reward.row(static_cast<Eigen::Index>(m)) =
        energy.reward.row(static_cast<Eigen::Index>(kept[m]));
  }
  return part;
}

// Exact cut (K = 2) or alpha-expansion from `labels`; returns the cycles run.
absl::StatusOr<int> Expand(const AssociativeEnergy& energy, const ExpansionOptions& options,
                           const CancelToken& cancel, std::vector<int32_t>* labels) {
  const size_t n = energy.num_nodes();
  const int k = energy.num_labels();
  MinCutGraph graph(static_cast<uint32_t>(n), energy.edges);
  Cut cut(n, energy.edges.size());
  if (k == 2) {
    FillBinary(energy, &cut);
    graph.Solve(cut.take, cut.keep, cut.forward, cut.backward, &cut.x);
    for (size_t i = 0; i < n; ++i) (*labels)[i] = cut.x[i];
    return 1;
  }
  double current = energy.Evaluate(*labels);
  std::vector<int32_t> proposal;
  int cycle = 1;
  for (; cycle <= options.max_cycles; ++cycle) {
    bool improved = false;
    for (int alpha = 0; alpha < k; ++alpha) {
      if (cancel.Cancelled()) return absl::CancelledError("inference cancelled");
      FillExpansion(energy, *labels, alpha, &cut);
      graph.Solve(cut.take, cut.keep, cut.forward, cut.backward, &cut.x);
      proposal = *labels;
      for (size_t i = 0; i < n; ++i) {
        if (cut.x[i]) proposal[i] = alpha;
      }
      const double value = energy.Evaluate(proposal);
      if (value < current - 1e-9 * std::max(1.0, std::abs(current))) {
        improved = true;
        current = value;
        labels->swap(proposal);
      }
    }
    if (!improved) break;
  }
  return std::min(cycle, options.max_cycles);
}

}  // namespace

absl::Status AssociativeEnergy::Validate() const {
  if (unary.rows() > 0 && unary.cols() < 1) return absl::InvalidArgumentError("unary: no labels");
  if (reward.rows() != static_cast<Eigen::Index>(edges.size()) ||
      (!edges.empty() && reward.cols() != unary.cols())) {
    return absl::InvalidArgumentError(absl::StrCat("reward: ", reward.rows(), " x ", reward.cols(),
                                                   ", expected ", edges.size(), " x ",
                                                   unary.cols()));
  }
  if (!unary.allFinite()) return absl::InvalidArgumentError("unary: non-finite cost");
  if (!reward.allFinite() || (reward.size() > 0 && reward.minCoeff() < 0)) {
    return absl::InvalidArgumentError("reward: every entry must be finite and >= 0");
  }
  const size_t n = num_nodes();
  for (size_t e = 0; e < edges.size(); ++e) {
    const auto [i, j] = edges[e];
    if (i >= n || j >= n || i == j) {
      return absl::InvalidArgumentError(
          absl::StrCat("edges[", e, "] = (", i, ", ", j, ") with ", n, " nodes"));
    }
  }
  return absl::OkStatus();
}

double AssociativeEnergy::Evaluate(const std::vector<int32_t>& labels) const {
  double value = 0;
  for (size_t i = 0; i < num_nodes(); ++i) value += unary(static_cast<Eigen::Index>(i), labels[i]);
  for (size_t e = 0; e < edges.size(); ++e) {
    const auto [i, j] = edges[e];
    if (labels[i] == labels[j]) value -= reward(static_cast<Eigen::Index>(e), labels[i]);
  }
  return value;
}

absl::Status ExpansionOptions::Validate() const {
  if (max_cycles < 1 || max_cycles > 1000) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_cycles: ", max_cycles, " is outside [1, 1000]"));
  }
  return absl::OkStatus();
}

absl::StatusOr<ExpansionResult> MinimizeAssociative(const AssociativeEnergy& energy,
                                                    const ExpansionOptions& options,
                                                    const CancelToken& cancel,
                                                    const std::vector<int32_t>& initial) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  if (absl::Status status = energy.Validate(); !status.ok()) return status;
  if (cancel.Cancelled()) return absl::CancelledError("inference cancelled");
  const size_t n = energy.num_nodes();
  const int k = energy.num_labels();
  ExpansionResult result;
  if (!initial.empty()) {
    if (initial.size() != n) {
      return absl::InvalidArgumentError(
          absl::StrCat("initial: ", initial.size(), " labels for ", n, " nodes"));
    }
    for (size_t i = 0; i < n; ++i) {
      if (initial[i] < 0 || initial[i] >= k) {
        return absl::InvalidArgumentError(
            absl::StrCat("initial[", i, "] = ", initial[i], " is outside [0, ", k, ")"));
      }
    }
    result.labels = initial;
  } else {
    result.labels = UnaryArgmin(energy.unary);
  }
  result.exact = k <= 2;
  if (n == 0 || k == 1) {
    result.energy = n == 0 ? 0 : energy.Evaluate(result.labels);
    return result;
  }

  // Nodes whose unary margin beats every reward they could collect keep
  // their unary argmin in every minimizer (and in every optimal move).
  const Persistency fixed = FindPersistent(energy);
  result.fixed_nodes = fixed.count;
  for (size_t i = 0; i < n; ++i) {
    if (fixed.label[i] >= 0) result.labels[i] = fixed.label[i];
  }
  if (fixed.count < n) {
    FreePart part = Restrict(energy, fixed, result.labels);
    absl::StatusOr<int> cycles = Expand(part.energy, options, cancel, &part.labels);
    if (!cycles.ok()) return cycles.status();
    result.cycles = *cycles;
    for (size_t f = 0; f < part.node.size(); ++f) result.labels[part.node[f]] = part.labels[f];
  }
  result.energy = energy.Evaluate(result.labels);
  return result;
}

}  // namespace percept::learn
