#include "core/rgbd/lp_inference.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <coin/ClpSimplex.hpp>
#include <coin/CoinPackedMatrix.hpp>

#include "absl/strings/str_cat.h"

namespace percept::rgbd {

double PairwiseEnergy::Evaluate(const std::vector<int32_t>& x) const {
  double e = 0;
  for (int i = 0; i < nodes; ++i) e += Unary(i, x[i]);
  for (size_t k = 0; k < edges.size(); ++k) e += Pairwise(k, x[edges[k].first], x[edges[k].second]);
  return e;
}

absl::Status PairwiseEnergy::Validate() const {
  if (nodes < 0 || labels < 1) return absl::InvalidArgumentError("energy: needs labels >= 1");
  if (unary.size() != static_cast<size_t>(nodes) * labels) {
    return absl::InvalidArgumentError(absl::StrCat("energy: ", unary.size(), " unary terms for ",
                                                   nodes, " nodes x ", labels, " labels"));
  }
  if (pairwise.size() != edges.size() * labels * labels) {
    return absl::InvalidArgumentError(
        absl::StrCat("energy: ", pairwise.size(), " pairwise terms for ", edges.size(), " edges"));
  }
  for (const auto& [i, j] : edges) {
    if (i < 0 || j < 0 || i >= nodes || j >= nodes || i == j) {
      return absl::InvalidArgumentError(absl::StrCat("energy: bad edge (", i, ", ", j, ")"));
    }
  }
  for (double v : unary) {
    if (!std::isfinite(v)) return absl::InvalidArgumentError("energy: non-finite unary term");
  }
  for (double v : pairwise) {
    if (!std::isfinite(v)) return absl::InvalidArgumentError("energy: non-finite pairwise term");
  }
  return absl::OkStatus();
}

namespace {

// Live labels per node after dead-end elimination (all live without it).
std::vector<std::vector<char>> LiveLabels(const PairwiseEnergy& en, bool eliminate) {
  const int n = en.nodes, l = en.labels;
  std::vector<std::vector<char>> live(n, std::vector<char>(l, 1));
  if (!eliminate) return live;
  // Incident edges: (edge, node is the edge's first end).
  std::vector<std::vector<std::pair<int, bool>>> incident(n);
  for (size_t k = 0; k < en.edges.size(); ++k) {
    incident[en.edges[k].first].emplace_back(static_cast<int>(k), true);
    incident[en.edges[k].second].emplace_back(static_cast<int>(k), false);
  }
  auto pair = [&](int k, bool first, int mine, int other) {
    return first ? en.Pairwise(k, mine, other) : en.Pairwise(k, other, mine);
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (int i = 0; i < n; ++i) {
      for (int b = 0; b < l; ++b) {
        if (!live[i][b]) continue;
        for (int a = 0; a < l; ++a) {
          if (a == b || !live[i][a]) continue;
          double gain = en.Unary(i, a) - en.Unary(i, b);
          for (const auto& [k, first] : incident[i]) {
            const int j = first ? en.edges[k].second : en.edges[k].first;
            double worst = -std::numeric_limits<double>::infinity();
            for (int c = 0; c < l; ++c) {
              if (live[j][c]) worst = std::max(worst, pair(k, first, a, c) - pair(k, first, b, c));
            }
            gain += worst;
            if (gain > 0) break;
          }
          if (gain <= 0) {
            live[i][b] = 0;
            changed = true;
            break;
          }
        }
      }
    }
  }
  return live;
}

}  // namespace

absl::StatusOr<LpResult> SolveLpRelaxation(const PairwiseEnergy& en, const CancelToken& cancel,
                                           const LpOptions& options) {
  if (auto st = en.Validate(); !st.ok()) return st;
  LpResult r;
  const int n = en.nodes, l = en.labels;
  if (n == 0) return r;
  if (cancel.Cancelled()) return absl::CancelledError("inference cancelled");
  const std::vector<std::vector<char>> live = LiveLabels(en, options.eliminate_dominated);
  // Columns: one per live label of a free node (more than one live label),
  // one per live label pair of an edge between free nodes.
  std::vector<int> fixed(n, -1), node_row(n, -1);
  std::vector<std::vector<int>> column(n, std::vector<int>(l, -1));
  std::vector<double> objective;
  double constant = 0;
  int rows = 0;
  for (int i = 0; i < n; ++i) {
    int count = 0, last = 0;
    for (int a = 0; a < l; ++a) count += live[i][a], last = live[i][a] ? a : last;
    if (count == 1) {
      fixed[i] = last;
      constant += en.Unary(i, last);
      continue;
    }
    node_row[i] = rows++;
    for (int a = 0; a < l; ++a) {
      if (!live[i][a]) continue;
      column[i][a] = static_cast<int>(objective.size());
      objective.push_back(en.Unary(i, a));
    }
  }
  std::vector<int> row_index, col_index;
  std::vector<double> value;
  auto put = [&](int row, int col, double v) {
    row_index.push_back(row);
    col_index.push_back(col);
    value.push_back(v);
  };
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < l; ++a) {
      if (column[i][a] >= 0) put(node_row[i], column[i][a], 1.0);
    }
  }
  for (size_t k = 0; k < en.edges.size(); ++k) {
    const auto [i, j] = en.edges[k];
    if (fixed[i] >= 0 && fixed[j] >= 0) {
      constant += en.Pairwise(k, fixed[i], fixed[j]);
    } else if (fixed[j] >= 0) {
      for (int a = 0; a < l; ++a) {
        if (column[i][a] >= 0) objective[column[i][a]] += en.Pairwise(k, a, fixed[j]);
      }
    } else if (fixed[i] >= 0) {
      for (int b = 0; b < l; ++b) {
        if (column[j][b] >= 0) objective[column[j][b]] += en.Pairwise(k, fixed[i], b);
      }
    } else {
      // Marginalization: sum_b mu_ij(a, b) = mu_i(a), sum_a mu_ij(a, b) = mu_j(b).
      std::vector<int> side_i(l, -1), side_j(l, -1);
      for (int a = 0; a < l; ++a) {
        if (column[i][a] >= 0) side_i[a] = rows++, put(side_i[a], column[i][a], -1.0);
      }
      for (int b = 0; b < l; ++b) {
        if (column[j][b] >= 0) side_j[b] = rows++, put(side_j[b], column[j][b], -1.0);
      }
      for (int a = 0; a < l; ++a) {
        for (int b = 0; b < l; ++b) {
          if (side_i[a] < 0 || side_j[b] < 0) continue;
          const int col = static_cast<int>(objective.size());
          objective.push_back(en.Pairwise(k, a, b));
          put(side_i[a], col, 1.0);
          put(side_j[b], col, 1.0);
        }
      }
    }
  }
  r.marginals.assign(static_cast<size_t>(n) * l, 0.0);
  r.lp_nodes = 0;
  for (int i = 0; i < n; ++i) r.lp_nodes += fixed[i] < 0;
  r.lower_bound = constant;
  if (r.lp_nodes > 0) {
    const int cols = static_cast<int>(objective.size());
    CoinPackedMatrix matrix(true, row_index.data(), col_index.data(), value.data(),
                            static_cast<CoinBigIndex>(value.size()));
    matrix.setDimensions(rows, cols);
    std::vector<double> col_lower(cols, 0.0), col_upper(cols, 1.0);
    std::vector<double> row_lower(rows, 0.0), row_upper(rows, 0.0);
    for (int i = 0; i < n; ++i) {
      if (node_row[i] >= 0) row_lower[node_row[i]] = row_upper[node_row[i]] = 1.0;
    }
    ClpSimplex model;
    model.setLogLevel(0);
    model.loadProblem(matrix, col_lower.data(), col_upper.data(), objective.data(),
                      row_lower.data(), row_upper.data());
    model.dual();
    if (!model.isProvenOptimal()) {
      return absl::InternalError(
          absl::StrCat("LP relaxation: Clp stopped with status ", model.status()));
    }
    const double* mu = model.primalColumnSolution();
    r.lower_bound += model.objectiveValue();
    for (int i = 0; i < n; ++i) {
      for (int a = 0; a < l; ++a) {
        if (column[i][a] >= 0) r.marginals[static_cast<size_t>(i) * l + a] = mu[column[i][a]];
      }
    }
  }
  r.labels.resize(n);
  r.integral = true;
  for (int i = 0; i < n; ++i) {
    double* row = &r.marginals[static_cast<size_t>(i) * l];
    if (fixed[i] >= 0) row[fixed[i]] = 1.0;
    double sum = 0;
    for (int a = 0; a < l; ++a) sum += std::max(0.0, row[a]);
    int best = 0;
    for (int a = 0; a < l; ++a) {
      row[a] = sum > 0 ? std::max(0.0, row[a]) / sum : 1.0 / l;
      if (row[a] > row[best]) best = a;
      if (row[a] > 1e-6 && row[a] < 1 - 1e-6) r.integral = false;
    }
    r.labels[i] = best;
  }
  r.energy = en.Evaluate(r.labels);
  return r;
}

}  // namespace percept::rgbd
