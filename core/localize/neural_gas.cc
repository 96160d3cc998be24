#include "core/localize/neural_gas.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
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

// Sorts keys made in index order: a stable least-significant-digit radix
// sort on the distance's upper 24 bits (sign, exponent and 15 mantissa
// bits; one pass per byte, without the mispredicted branches of a
// comparison sort), then an insertion sort on the whole keys, which moves
// only the rare keys whose upper bits tie.
void SortKeys(std::vector<uint64_t>* keys, std::vector<uint64_t>* scratch) {
  constexpr int kPasses = 3, kFirstShift = 40;
  std::array<std::array<uint32_t, 257>, kPasses> start{};
  for (const uint64_t k : *keys)
    for (int pass = 0; pass < kPasses; ++pass)
      ++start[pass][((k >> (kFirstShift + 8 * pass)) & 0xff) + 1];
  for (int pass = 0; pass < kPasses; ++pass) {
    std::array<uint32_t, 257>& at = start[pass];
    const int shift = kFirstShift + 8 * pass;
    // A byte all keys share leaves the order as it is.
    if (std::find(at.begin(), at.end(), keys->size()) != at.end()) continue;
    for (size_t b = 1; b < at.size(); ++b) at[b] += at[b - 1];
    for (const uint64_t k : *keys) (*scratch)[at[(k >> shift) & 0xff]++] = k;
    keys->swap(*scratch);
  }
  std::vector<uint64_t>& v = *keys;
  for (size_t i = 1; i < v.size(); ++i) {
    const uint64_t key = v[i];
    size_t j = i;
    for (; j > 0 && key < v[j - 1]; --j) v[j] = v[j - 1];
    v[j] = key;
  }
}

// The `ranks` smallest keys in order into `nearest` (one pass; each key
// is compared with the worst kept one, and the few nearer ones inserted).
void SmallestKeys(const std::vector<uint64_t>& keys, size_t ranks, std::vector<uint64_t>* nearest) {
  uint64_t* kept_keys = nearest->data();
  size_t kept = 0;
  uint64_t worst = std::numeric_limits<uint64_t>::max();
  for (const uint64_t key : keys) {
    if (key >= worst) continue;
    size_t at = kept < ranks ? kept++ : kept - 1;
    for (; at > 0 && key < kept_keys[at - 1]; --at) kept_keys[at] = kept_keys[at - 1];
    kept_keys[at] = key;
    if (kept == ranks) worst = kept_keys[ranks - 1];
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
      SmallestKeys(keys, ranks, &nearest);
      order = nearest.data();
    } else {
      SortKeys(&keys, &scratch);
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
