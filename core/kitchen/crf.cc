#include "core/kitchen/crf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include <dlib/optimization.h>

#include "absl/strings/str_cat.h"

namespace percept::kitchen {
namespace {

double LogSumExp(const std::vector<double>& v) {
  const double m = *std::max_element(v.begin(), v.end());
  double s = 0;
  for (double x : v) s += std::exp(x - m);
  return m + std::log(s);
}

std::vector<std::vector<int>> Adjacency(const CrfGraph& g) {
  std::vector<std::vector<int>> adj(g.features.size());
  for (const auto& [i, j] : g.edges) {
    adj[i].push_back(j);
    adj[j].push_back(i);
  }
  return adj;
}

absl::Status CheckGraph(const CrfGraph& g, int features) {
  for (const auto& x : g.features) {
    if (static_cast<int>(x.size()) != features) {
      return absl::InvalidArgumentError(
          absl::StrCat("crf: an item has ", x.size(), " features, the model ", features));
    }
    for (double v : x) {
      if (!std::isfinite(v)) return absl::InvalidArgumentError("crf: a feature is not finite");
    }
  }
  const int n = static_cast<int>(g.features.size());
  for (const auto& [i, j] : g.edges) {
    if (i < 0 || j < 0 || i >= n || j >= n || i == j)
      return absl::InvalidArgumentError(absl::StrCat("crf: bad edge (", i, ", ", j, ")"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CrfOptions::Validate() const {
  if (!(l2 >= 0)) return absl::InvalidArgumentError("crf l2: must be >= 0");
  if (max_iterations < 1) return absl::InvalidArgumentError("crf max_iterations: must be >= 1");
  if (!(tolerance > 0)) return absl::InvalidArgumentError("crf tolerance: must be > 0");
  if (max_exact_states < 1) return absl::InvalidArgumentError("crf max_exact_states: must be >= 1");
  if (bp_iterations < 1) return absl::InvalidArgumentError("crf bp_iterations: must be >= 1");
  if (!(bp_damping >= 0 && bp_damping < 1))
    return absl::InvalidArgumentError("crf bp_damping: must be in [0, 1)");
  return absl::OkStatus();
}

Crf::Crf(std::vector<std::string> labels, int features)
    : labels_(std::move(labels)),
      features_(features),
      weights_(2 * labels_.size() * (features + 1), 0.0),
      mean_(features, 0.0),
      scale_(features, 1.0) {}

void Crf::set_scaling(std::vector<double> mean, std::vector<double> scale) {
  mean_ = std::move(mean);
  scale_ = std::move(scale);
}

std::vector<double> Crf::Scaled(const std::vector<double>& raw) const {
  std::vector<double> x(features_ + 1, 1.0);
  for (int f = 0; f < features_; ++f) x[f] = (raw[f] - mean_[f]) / scale_[f];
  return x;
}

double Crf::Node(const std::vector<double>& x, int label, const std::vector<double>& w) const {
  const double* l = &w[label * (features_ + 1)];
  double s = 0;
  for (int f = 0; f <= features_; ++f) s += l[f] * x[f];
  return s;
}

double Crf::Edge(const std::vector<double>& xi, const std::vector<double>& xj, int label,
                 const std::vector<double>& w) const {
  const double* l = &w[(num_labels() + label) * (features_ + 1)];
  double s = 0;
  for (int f = 0; f <= features_; ++f) s += l[f] * xi[f] * xj[f];
  return s;
}

double Crf::Objective(const std::vector<CrfGraph>& scaled, const std::vector<double>& w, double l2,
                      std::vector<double>* gradient) const {
  const int L = num_labels(), F1 = features_ + 1;
  double value = 0;
  if (gradient) gradient->assign(w.size(), 0.0);
  std::vector<double> score(L), p(L);
  double items = 0;
  for (const CrfGraph& g : scaled) {
    for (int y : g.labels) items += y >= 0;
  }
  const double per_item = items > 0 ? 1.0 / items : 1.0;
  for (const CrfGraph& g : scaled) {
    const auto adj = Adjacency(g);
    for (size_t i = 0; i < g.features.size(); ++i) {
      const int y = g.labels[i];
      if (y < 0) continue;
      const auto& xi = g.features[i];
      for (int l = 0; l < L; ++l) {
        score[l] = Node(xi, l, w);
        for (int j : adj[i]) {
          if (g.labels[j] == l) score[l] += Edge(xi, g.features[j], l, w);
        }
      }
      const double z = LogSumExp(score);
      value -= (score[y] - z) * per_item;
      if (!gradient) continue;
      for (int l = 0; l < L; ++l) p[l] = std::exp(score[l] - z);
      for (int l = 0; l < L; ++l) {
        const double coef = (p[l] - (l == y ? 1.0 : 0.0)) * per_item;
        double* gn = &(*gradient)[l * F1];
        for (int f = 0; f < F1; ++f) gn[f] += coef * xi[f];
        double* ge = &(*gradient)[(L + l) * F1];
        for (int j : adj[i]) {
          if (g.labels[j] != l) continue;
          const auto& xj = g.features[j];
          for (int f = 0; f < F1; ++f) ge[f] += coef * xi[f] * xj[f];
        }
      }
    }
  }
  for (size_t k = 0; k < w.size(); ++k) {
    value += 0.5 * l2 * w[k] * w[k];
    if (gradient) (*gradient)[k] += l2 * w[k];
  }
  return value;
}

absl::StatusOr<Crf> Crf::Train(std::vector<std::string> labels, const std::vector<CrfGraph>& graphs,
                               const CrfOptions& options, const CancelToken& cancel) {
  if (auto s = options.Validate(); !s.ok()) return s;
  if (labels.size() < 2) return absl::InvalidArgumentError("crf: needs at least two labels");
  int features = -1;
  std::vector<double> sum, sq;
  int count = 0;
  for (const CrfGraph& g : graphs) {
    if (g.labels.size() != g.features.size())
      return absl::InvalidArgumentError("crf: a graph's labels do not match its items");
    for (size_t i = 0; i < g.features.size(); ++i) {
      if (features < 0) {
        features = static_cast<int>(g.features[i].size());
        sum.assign(features, 0);
        sq.assign(features, 0);
      }
      if (g.labels[i] >= static_cast<int>(labels.size()))
        return absl::InvalidArgumentError(
            absl::StrCat("crf: label ", g.labels[i], " out of range"));
      if (g.labels[i] < 0) continue;
      ++count;
      if (static_cast<int>(g.features[i].size()) != features)
        return absl::InvalidArgumentError("crf: items have different feature lengths");
      for (int f = 0; f < features; ++f) {
        sum[f] += g.features[i][f];
        sq[f] += g.features[i][f] * g.features[i][f];
      }
    }
  }
  if (count == 0) return absl::InvalidArgumentError("crf: no labeled training item");
  for (const CrfGraph& g : graphs) {
    if (auto s = CheckGraph(g, features); !s.ok()) return s;
  }
  Crf crf(std::move(labels), features);
  std::vector<double> mean(features), scale(features);
  for (int f = 0; f < features; ++f) {
    mean[f] = sum[f] / count;
    scale[f] = std::sqrt(std::max(sq[f] / count - mean[f] * mean[f], 0.0));
    if (scale[f] < 1e-9) scale[f] = 1;
  }
  crf.set_scaling(mean, scale);
  std::vector<CrfGraph> scaled = graphs;
  for (CrfGraph& g : scaled) {
    for (auto& x : g.features) x = crf.Scaled(x);
  }
  const size_t n = crf.weights_.size();
  dlib::matrix<double, 0, 1> w(static_cast<long>(n));
  w = 0;
  auto to_vec = [&](const dlib::matrix<double, 0, 1>& m) {
    return std::vector<double>(m.begin(), m.end());
  };
  auto f = [&](const dlib::matrix<double, 0, 1>& m) {
    if (cancel.Cancelled()) return 0.0;
    return crf.Objective(scaled, to_vec(m), options.l2, nullptr);
  };
  auto df = [&](const dlib::matrix<double, 0, 1>& m) {
    std::vector<double> g;
    crf.Objective(scaled, to_vec(m), options.l2, &g);
    dlib::matrix<double, 0, 1> out(static_cast<long>(n));
    for (size_t k = 0; k < n; ++k) out(static_cast<long>(k)) = g[k];
    return out;
  };
  dlib::find_min(dlib::lbfgs_search_strategy(10),
                 dlib::objective_delta_stop_strategy(options.tolerance, options.max_iterations), f,
                 df, w, -std::numeric_limits<double>::infinity());
  if (cancel.Cancelled()) return absl::CancelledError("crf training cancelled");
  crf.weights_ = to_vec(w);
  return crf;
}

absl::StatusOr<Crf::Result> Crf::Infer(const CrfGraph& graph, const CrfOptions& options) const {
  if (auto s = options.Validate(); !s.ok()) return s;
  if (auto s = CheckGraph(graph, features_); !s.ok()) return s;
  const int L = num_labels();
  const size_t n = graph.features.size();
  std::vector<std::vector<double>> x(n);
  for (size_t i = 0; i < n; ++i) x[i] = Scaled(graph.features[i]);
  const auto adj = Adjacency(graph);
  Result r;
  r.labels.assign(n, 0);
  r.confidence.assign(n, 0);
  r.marginals.assign(n, std::vector<double>(L, 0));
  std::vector<std::vector<double>> unary(n, std::vector<double>(L));
  for (size_t i = 0; i < n; ++i) {
    for (int l = 0; l < L; ++l) unary[i][l] = Node(x[i], l, weights_);
  }
  // Connected components.
  std::vector<int> comp(n, -1);
  std::vector<std::vector<int>> components;
  for (size_t s = 0; s < n; ++s) {
    if (comp[s] >= 0) continue;
    components.emplace_back();
    std::vector<int> stack{static_cast<int>(s)};
    comp[s] = static_cast<int>(components.size() - 1);
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      components.back().push_back(i);
      for (int j : adj[i]) {
        if (comp[j] < 0) {
          comp[j] = comp[s];
          stack.push_back(j);
        }
      }
    }
  }
  for (const auto& members : components) {
    double states = 1;
    for (size_t k = 0; k < members.size(); ++k) states *= L;
    if (states <= options.max_exact_states) {
      // Exact: enumerate every joint labeling of the component.
      std::vector<int> local(n, -1);
      for (size_t k = 0; k < members.size(); ++k) local[members[k]] = static_cast<int>(k);
      std::vector<std::pair<int, int>> edges;
      for (const auto& [i, j] : graph.edges) {
        if (comp[i] == comp[members[0]]) edges.emplace_back(i, j);
      }
      std::vector<int> y(members.size(), 0);
      std::vector<double> energies;
      std::vector<std::vector<int>> configs;
      const long total = static_cast<long>(states);
      for (long c = 0; c < total; ++c) {
        long v = c;
        for (size_t k = 0; k < members.size(); ++k) {
          y[k] = static_cast<int>(v % L);
          v /= L;
        }
        double e = 0;
        for (size_t k = 0; k < members.size(); ++k) e += unary[members[k]][y[k]];
        for (const auto& [i, j] : edges) {
          const int yi = y[local[i]];
          if (yi == y[local[j]]) e += Edge(x[i], x[j], yi, weights_);
        }
        energies.push_back(e);
        configs.push_back(y);
      }
      const double z = LogSumExp(energies);
      for (size_t c = 0; c < configs.size(); ++c) {
        const double p = std::exp(energies[c] - z);
        for (size_t k = 0; k < members.size(); ++k) r.marginals[members[k]][configs[c][k]] += p;
      }
      continue;
    }
    // Loopy sum-product belief propagation in the log domain.
    r.exact = false;
    std::map<std::pair<int, int>, std::vector<double>>
        msg;  // (from, to) -> log message over to's labels
    for (int i : members) {
      for (int j : adj[i]) msg[{i, j}] = std::vector<double>(L, 0.0);
    }
    std::vector<double> incoming(L), out(L), terms(L);
    for (int it = 0; it < options.bp_iterations; ++it) {
      for (int i : members) {
        for (int j : adj[i]) {
          for (int yi = 0; yi < L; ++yi) {
            incoming[yi] = unary[i][yi];
            for (int k : adj[i]) {
              if (k != j) incoming[yi] += msg[{k, i}][yi];
            }
          }
          for (int yj = 0; yj < L; ++yj) {
            for (int yi = 0; yi < L; ++yi) {
              terms[yi] = incoming[yi] + (yi == yj ? Edge(x[i], x[j], yi, weights_) : 0.0);
            }
            out[yj] = LogSumExp(terms);
          }
          const double norm = LogSumExp(out);
          auto& m = msg[{i, j}];
          for (int yj = 0; yj < L; ++yj) {
            m[yj] = options.bp_damping * m[yj] + (1 - options.bp_damping) * (out[yj] - norm);
          }
        }
      }
    }
    for (int i : members) {
      std::vector<double> b = unary[i];
      for (int k : adj[i]) {
        for (int l = 0; l < L; ++l) b[l] += msg[{k, i}][l];
      }
      const double z = LogSumExp(b);
      for (int l = 0; l < L; ++l) r.marginals[i][l] = std::exp(b[l] - z);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const auto& m = r.marginals[i];
    r.labels[i] = static_cast<int>(std::max_element(m.begin(), m.end()) - m.begin());
    r.confidence[i] = m[r.labels[i]];
  }
  return r;
}

void Crf::ToProto(v1::KitchenCrf* proto) const {
  proto->Clear();
  for (const auto& l : labels_) proto->add_labels(l);
  proto->set_features(features_);
  for (double w : weights_) proto->add_weights(w);
  for (double m : mean_) proto->add_feature_mean(m);
  for (double s : scale_) proto->add_feature_scale(s);
}

absl::StatusOr<Crf> Crf::FromProto(const v1::KitchenCrf& proto) {
  const int L = proto.labels_size(), F = static_cast<int>(proto.features());
  if (L < 2) return absl::InvalidArgumentError("kitchen crf: needs at least two labels");
  if (F < 1 || F > 1000) return absl::InvalidArgumentError("kitchen crf: bad feature count");
  if (proto.weights_size() != 2 * L * (F + 1))
    return absl::InvalidArgumentError(absl::StrCat("kitchen crf: ", proto.weights_size(),
                                                   " weights, expected ", 2 * L * (F + 1)));
  if (proto.feature_mean_size() != F || proto.feature_scale_size() != F)
    return absl::InvalidArgumentError("kitchen crf: feature scaling does not match the features");
  for (double s : proto.feature_scale()) {
    if (!(s > 0) || !std::isfinite(s))
      return absl::InvalidArgumentError("kitchen crf: feature scales must be finite and > 0");
  }
  for (double w : proto.weights()) {
    if (!std::isfinite(w)) return absl::InvalidArgumentError("kitchen crf: a weight is not finite");
  }
  Crf crf({proto.labels().begin(), proto.labels().end()}, F);
  crf.weights_.assign(proto.weights().begin(), proto.weights().end());
  crf.set_scaling({proto.feature_mean().begin(), proto.feature_mean().end()},
                  {proto.feature_scale().begin(), proto.feature_scale().end()});
  return crf;
}

}  // namespace percept::kitchen
