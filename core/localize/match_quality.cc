#include "core/localize/match_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace percept::localize {

double ModeSplit(const std::vector<double>& distances) {
  constexpr int kBins = 32;
  const double inf = std::numeric_limits<double>::infinity();
  if (distances.size() < 4) return inf;
  const double top = *std::max_element(distances.begin(), distances.end());
  if (!(top > 0)) return inf;
  std::vector<double> hist(kBins, 0), smooth(kBins, 0);
  for (double d : distances) hist[std::min(kBins - 1, static_cast<int>(d / top * kBins))] += 1;
  for (int i = 0; i < kBins; ++i)
    smooth[i] =
        0.25 * (i > 0 ? hist[i - 1] : 0) + 0.5 * hist[i] + 0.25 * (i + 1 < kBins ? hist[i + 1] : 0);
  std::vector<int> peaks;
  for (int i = 0; i < kBins; ++i) {
    const double left = i > 0 ? smooth[i - 1] : -1, right = i + 1 < kBins ? smooth[i + 1] : -1;
    if (smooth[i] > 0 && smooth[i] >= left && smooth[i] > right) peaks.push_back(i);
  }
  if (peaks.size() < 2) return inf;
  const int first = peaks.front();
  int other = peaks[1];
  for (size_t k = 1; k < peaks.size(); ++k)
    if (smooth[peaks[k]] > smooth[other]) other = peaks[k];
  int valley = first + 1;
  for (int i = first + 1; i < other; ++i)
    if (smooth[i] < smooth[valley]) valley = i;
  // A valley hardly lower than the smaller peak is noise, not two modes.
  if (smooth[valley] > 0.8 * std::min(smooth[first], smooth[other])) return inf;
  return (valley + 0.5) * top / kBins;
}

MatchQuality QualityOfSamples(const cloud::Points& model_samples,
                              const cloud::Points& data_samples) {
  MatchQuality q;
  for (const auto& m : model_samples) {
    float best = std::numeric_limits<float>::max();
    for (const auto& d : data_samples) best = std::min(best, (m - d).squaredNorm());
    q.distances.push_back(std::sqrt(best));
  }
  q.split = ModeSplit(q.distances);
  double sum = 0, count = 0;
  for (double d : q.distances)
    if (d <= q.split) sum += d, count += 1;
  if (count == 0) return q;
  q.mu = sum / count;
  double var = 0;
  for (double d : q.distances)
    if (d <= q.split) var += (d - q.mu) * (d - q.mu);
  q.sigma = std::sqrt(var / count);
  q.d = q.mu + 3 * q.sigma;
  q.near_share = count / q.distances.size();
  return q;
}

absl::StatusOr<MatchQuality> EvaluateMatch(const cloud::Points& model, const cloud::Points& data,
                                           const NeuralGasOptions& gas) {
  auto a = NeuralGas(model, gas);
  if (!a.ok()) return a.status();
  NeuralGasOptions other = gas;
  other.seed = gas.seed + 1;
  auto b = NeuralGas(data, other);
  if (!b.ok()) return b.status();
  return QualityOfSamples(*a, *b);
}

}  // namespace percept::localize
