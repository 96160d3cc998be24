#include "core/localize/neural_gas.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"

namespace percept::localize {
namespace {

// Up to this many ranks are kept by insertion (one pass over the units).
constexpr size_t kInsertionRanks = 24;

}  // namespace

absl::Status NeuralGasOptions::Validate() const {
  if (samples < 1) return absl::InvalidArgumentError("neural gas samples must be >= 1");
  if (!(lambda_initial > 0 && lambda_final > 0))
    return absl::InvalidArgumentError("neural gas lambda_initial and lambda_final must be > 0");
  if (!(epsilon_initial > 0 && epsilon_initial <= 1 && epsilon_final > 0 && epsilon_final <= 1))
    return absl::InvalidArgumentError(
        "neural gas epsilon_initial and epsilon_final must be in (0, 1]");
  if (t_max < 1) return absl::InvalidArgumentError("neural gas t_max must be >= 1");
  return absl::OkStatus();
}

absl::StatusOr<cloud::Points> NeuralGas(const cloud::Points& points, const NeuralGasOptions& o) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  cloud::Points input;
  for (const auto& p : points)
    if (p.allFinite()) input.push_back(p);
  if (input.size() < static_cast<size_t>(o.samples))
    return absl::InvalidArgumentError(absl::StrCat("neural gas needs at least ", o.samples,
                                                   " finite points, got ", input.size()));
  std::mt19937_64 rng(o.seed);
  std::vector<size_t> pick(input.size());
  std::iota(pick.begin(), pick.end(), 0);
  std::shuffle(pick.begin(), pick.end(), rng);
  const size_t n = o.samples;
  std::vector<Eigen::Vector3f> w(n);
  for (size_t i = 0; i < n; ++i) w[i] = input[pick[i]];
  std::uniform_int_distribution<size_t> any(0, input.size() - 1);
  std::vector<float> dist(n);
  std::vector<uint32_t> order(n);
  for (int t = 0; t < o.t_max; ++t) {
    const double frac = static_cast<double>(t) / o.t_max;
    const double lambda = o.lambda_initial * std::pow(o.lambda_final / o.lambda_initial, frac);
    const double eps = o.epsilon_initial * std::pow(o.epsilon_final / o.epsilon_initial, frac);
    const Eigen::Vector3f xi = input[any(rng)];
    for (size_t i = 0; i < n; ++i) dist[i] = (w[i] - xi).squaredNorm();
    // Ranks beyond 20 lambda move the vector by less than eps * 2e-9: skip them.
    const size_t ranks = std::min(n, static_cast<size_t>(std::ceil(20 * lambda)) + 1);
    // The `ranks` nearest in order of distance (ties by index, so the
    // result does not depend on the selection algorithm): few ranks (late
    // steps, small lambda) by insertion into a short sorted list, many by
    // selection.
    const auto nearer = [&](uint32_t a, uint32_t b) {
      return dist[a] < dist[b] || (dist[a] == dist[b] && a < b);
    };
    if (ranks <= kInsertionRanks) {
      size_t kept = 0;
      for (uint32_t i = 0; i < n; ++i) {
        if (kept == ranks && !nearer(i, order[kept - 1])) continue;
        size_t at = kept < ranks ? kept++ : kept - 1;
        for (; at > 0 && nearer(i, order[at - 1]); --at) order[at] = order[at - 1];
        order[at] = i;
      }
    } else {
      std::iota(order.begin(), order.end(), 0u);
      if (ranks < n)
        std::nth_element(order.begin(), order.begin() + ranks - 1, order.end(), nearer);
      std::sort(order.begin(), order.begin() + ranks, nearer);
    }
    // exp(-k / lambda) as powers of exp(-1 / lambda).
    const double decay = std::exp(-1 / lambda);
    double weight = eps;
    for (size_t k = 0; k < ranks; ++k, weight *= decay) {
      const float step = static_cast<float>(weight);
      w[order[k]] += step * (xi - w[order[k]]);
    }
  }
  return w;
}

double QuantizationError(const cloud::Points& points, const cloud::Points& samples) {
  double total = 0;
  size_t count = 0;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    float best = std::numeric_limits<float>::max();
    for (const auto& s : samples) best = std::min(best, (p - s).squaredNorm());
    total += std::sqrt(best);
    ++count;
  }
  return count ? total / count : 0;
}

}  // namespace percept::localize
