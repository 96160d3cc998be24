#include "core/localize/neural_gas.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"

namespace percept::localize {
namespace {

// Up to this many ranks are kept by insertion (one pass over the units).
constexpr size_t kInsertionRanks = 24;

// A unit's squared distance (>= 0: its bits order as the values) above its
// index: keys order by distance, ties by index.
uint64_t RankKey(float squared_distance, uint32_t index) {
  return static_cast<uint64_t>(std::bit_cast<uint32_t>(squared_distance)) << 32 | index;
}

// Sorts keys made in index order by their distance bits: a stable
// least-significant-digit radix sort, one pass per byte (without the
// mispredicted branches of a comparison sort), so ties keep index order.
void RadixSort(std::vector<uint64_t>* keys, std::vector<uint64_t>* scratch) {
  for (int shift = 32; shift < 64; shift += 8) {
    std::array<uint32_t, 257> start{};
    for (const uint64_t k : *keys) ++start[((k >> shift) & 0xff) + 1];
    // A byte all keys share leaves the order as it is.
    if (std::find(start.begin(), start.end(), keys->size()) != start.end()) continue;
    for (size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    for (const uint64_t k : *keys) (*scratch)[start[(k >> shift) & 0xff]++] = k;
    keys->swap(*scratch);
  }
}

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
  std::vector<float> wx(n), wy(n), wz(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = input[pick[i]];
    wx[i] = p.x(), wy[i] = p.y(), wz[i] = p.z();
  }
  std::uniform_int_distribution<size_t> any(0, input.size() - 1);
  std::vector<uint64_t> keys(n), scratch(n), nearest(kInsertionRanks);
  for (int t = 0; t < o.t_max; ++t) {
    const double frac = static_cast<double>(t) / o.t_max;
    const double lambda = o.lambda_initial * std::pow(o.lambda_final / o.lambda_initial, frac);
    const double eps = o.epsilon_initial * std::pow(o.epsilon_final / o.epsilon_initial, frac);
    const Eigen::Vector3f xi = input[any(rng)];
    const float x = xi.x(), y = xi.y(), z = xi.z();
    for (size_t i = 0; i < n; ++i) {
      const float dx = wx[i] - x, dy = wy[i] - y, dz = wz[i] - z;
      // Summed as Eigen's squaredNorm() (x + (y + z)).
      keys[i] = RankKey(dx * dx + (dy * dy + dz * dz), static_cast<uint32_t>(i));
    }
    // Ranks beyond 20 lambda move the vector by less than eps * 2e-9: skip them.
    const size_t ranks = std::min(n, static_cast<size_t>(std::ceil(20 * lambda)) + 1);
    // The `ranks` nearest in order of distance (ties by index: the keys'
    // order, so the result does not depend on the selection algorithm):
    // few ranks (late steps, small lambda) by insertion into a short
    // sorted list, many by sorting all.
    const uint64_t* order = keys.data();
    if (ranks <= kInsertionRanks) {
      size_t kept = 0;
      for (const uint64_t key : keys) {
        if (kept == ranks && key >= nearest[kept - 1]) continue;
        size_t at = kept < ranks ? kept++ : kept - 1;
        for (; at > 0 && key < nearest[at - 1]; --at) nearest[at] = nearest[at - 1];
        nearest[at] = key;
      }
      order = nearest.data();
    } else {
      RadixSort(&keys, &scratch);
      order = keys.data();
    }
    // exp(-k / lambda) as powers of exp(-1 / lambda).
    const double decay = std::exp(-1 / lambda);
    double weight = eps;
    for (size_t k = 0; k < ranks; ++k, weight *= decay) {
      const float step = static_cast<float>(weight);
      const uint32_t i = static_cast<uint32_t>(order[k]);
      wx[i] += step * (x - wx[i]);
      wy[i] += step * (y - wy[i]);
      wz[i] += step * (z - wz[i]);
    }
  }
  cloud::Points w(n);
  for (size_t i = 0; i < n; ++i) w[i] = {wx[i], wy[i], wz[i]};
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
