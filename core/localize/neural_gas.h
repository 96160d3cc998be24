// Competitive subsampling by neural gas (cascade paper, section V-C-1;
// Martinetz and Schulten): N reference vectors, initialised with random
// input points, are adapted to t_max random inputs xi by
//   w_i += eps(t) exp(-k_i(xi) / lambda(t)) (xi - w_i),
// k_i the rank of w_i by distance to xi, with lambda and eps decaying
// geometrically from their initial to their final values. The result
// minimises the expected quantisation error and spreads the samples so
// that each one stands for about as many input points (entropy), unlike a
// uniform random pick that follows the scanner's density.
#pragma once

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::localize {

struct NeuralGasOptions {
  int samples = 250;           // N, >= 1 (the paper: 250).
  double lambda_initial = 10;  // The paper's values.
  double lambda_final = 0.01;
  double epsilon_initial = 0.5;
  double epsilon_final = 0.005;
  int t_max = 10000;  // Adaptation steps, >= 1.
  uint64_t seed = 1;
  absl::Status Validate() const;
};

// N points; INVALID_ARGUMENT when `points` has fewer than N finite ones.
absl::StatusOr<cloud::Points> NeuralGas(const cloud::Points& points,
                                        const NeuralGasOptions& options);

// The mean distance from each finite point to its nearest sample (the
// quantisation error E(D, A) of the paper).
double QuantizationError(const cloud::Points& points, const cloud::Points& samples);

}  // namespace percept::localize
