#include "core/rgbd/lp_inference.h"

#include <algorithm>
#include <cmath>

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

absl::StatusOr<LpResult> SolveLpRelaxation(const PairwiseEnergy& en, const CancelToken& cancel) {
  if (auto st = en.Validate(); !st.ok()) return st;
  LpResult r;
  const int n = en.nodes, l = en.labels;
  const int e = static_cast<int>(en.edges.size());
  if (n == 0) return r;
  if (cancel.Cancelled()) return absl::CancelledError("inference cancelled");
  const int node_cols = n * l, cols = node_cols + e * l * l;
  const int rows = n + 2 * e * l;
  std::vector<int> row_index, col_index;
  std::vector<double> value;
  row_index.reserve(static_cast<size_t>(node_cols) + 4 * e * l * l);
  auto put = [&](int row, int col, double v) {
    row_index.push_back(row);
    col_index.push_back(col);
    value.push_back(v);
  };
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < l; ++a) put(i, i * l + a, 1.0);
  }
  for (int k = 0; k < e; ++k) {
    const auto [i, j] = en.edges[k];
    const int base = n + 2 * k * l;  // Rows: side 0 (node i) labels, then side 1 (node j).
    for (int a = 0; a < l; ++a) {
      put(base + a, i * l + a, -1.0);
      put(base + l + a, j * l + a, -1.0);
      for (int b = 0; b < l; ++b) {
        const int col = node_cols + (k * l + a) * l + b;
        put(base + a, col, 1.0);
        put(base + l + b, col, 1.0);
      }
    }
  }
  CoinPackedMatrix matrix(true, row_index.data(), col_index.data(), value.data(),
                          static_cast<CoinBigIndex>(value.size()));
  matrix.setDimensions(rows, cols);
  std::vector<double> objective(cols), col_lower(cols, 0.0), col_upper(cols, 1.0);
  std::copy(en.unary.begin(), en.unary.end(), objective.begin());
  std::copy(en.pairwise.begin(), en.pairwise.end(), objective.begin() + node_cols);
  std::vector<double> row_lower(rows, 0.0), row_upper(rows, 0.0);
  std::fill(row_lower.begin(), row_lower.begin() + n, 1.0);
  std::fill(row_upper.begin(), row_upper.begin() + n, 1.0);
  ClpSimplex model;
  model.setLogLevel(0);
  model.loadProblem(matrix, col_lower.data(), col_upper.data(), objective.data(), row_lower.data(),
                    row_upper.data());
  model.dual();
  if (!model.isProvenOptimal()) {
    return absl::InternalError(
        absl::StrCat("LP relaxation: Clp stopped with status ", model.status()));
  }
  const double* mu = model.primalColumnSolution();
  r.lower_bound = model.objectiveValue();
  r.marginals.resize(static_cast<size_t>(node_cols));
  r.labels.resize(n);
  r.integral = true;
  for (int i = 0; i < n; ++i) {
    double sum = 0;
    for (int a = 0; a < l; ++a) sum += std::max(0.0, mu[i * l + a]);
    int best = 0;
    for (int a = 0; a < l; ++a) {
      const double m = sum > 0 ? std::max(0.0, mu[i * l + a]) / sum : 1.0 / l;
      r.marginals[i * l + a] = m;
      if (m > r.marginals[i * l + best]) best = a;
      if (m > 1e-6 && m < 1 - 1e-6) r.integral = false;
    }
    r.labels[i] = best;
  }
  r.energy = en.Evaluate(r.labels);
  return r;
}

}  // namespace percept::rgbd
