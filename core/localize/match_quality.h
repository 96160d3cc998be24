// Match quality (cascade paper, section V-C-2): after registration, model
// and data are both subsampled to the same number of points by neural gas
// (neural_gas.h); the distances from each model sample to its closest data
// sample form two modes (matched surface near zero, unmatched parts far);
// the histogram is split at the valley between them, and the near mode's
// mean mu and standard deviation sigma give D = mu + 3 sigma (metres;
// small is good).
#pragma once

#include <vector>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"
#include "core/localize/neural_gas.h"

namespace percept::localize {

struct MatchQuality {
  double d = 0;  // mu + 3 sigma, metres.
  double mu = 0, sigma = 0;
  double split = 0;               // Distance separating the modes (inf when unimodal).
  double near_share = 0;          // Share of distances in the near mode.
  std::vector<double> distances;  // Closest distances, one per model sample.
};

// The split of a distance sample between its two modes: the valley of a
// 32-bin histogram (smoothed by a 5-bin triangle) between its first and
// its highest other peak; +inf when it has one peak (or the valley is
// above 80 % of the smaller peak).
double ModeSplit(const std::vector<double>& distances);

// `model` already registered (in the data frame); both are subsampled
// with `gas` (samples 250 in the paper). INVALID_ARGUMENT when either has
// fewer finite points than gas.samples.
absl::StatusOr<MatchQuality> EvaluateMatch(const cloud::Points& model, const cloud::Points& data,
                                           const NeuralGasOptions& gas);

// The same from samples already drawn.
MatchQuality QualityOfSamples(const cloud::Points& model_samples,
                              const cloud::Points& data_samples);

}  // namespace percept::localize
