// Discretization of a continuous feature for the BLN (bln paper, section
// VII: "we discretized the continuous 2D and 3D features ... using
// expectation maximization clustering as implemented in WEKA, which
// resulted in domain sizes ranging from two to ten"). A 1-D Gaussian
// mixture is fitted with cv::ml::EM for every cluster count in
// [min_clusters, max_clusters] (capped by the distinct values), adding
// clusters while the held-out log-likelihood over `folds` folds still grows,
// as WEKA's EM chooses the count by cross-validation; the mixture is then
// refitted on all values. At most max_values values are used (an even
// subsample), which bounds the cost. A value's bin is its most probable component; bins are
// ordered by their means.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace percept::bln {

struct DiscretizerOptions {
  int min_clusters = 2;
  int max_clusters = 10;
  int folds = 5;             // Cross-validation folds; >= 2.
  int max_iterations = 100;  // EM iterations per fit.
  int max_values = 600;      // Subsample above this.
  uint64_t seed = 1;         // Fold assignment.
  absl::Status Validate() const;
};

class Discretizer {
 public:
  // A single bin when the values have fewer than two distinct values.
  // INVALID_ARGUMENT for no values or a non-finite one.
  static absl::StatusOr<Discretizer> Fit(const std::vector<double>& values,
                                         const DiscretizerOptions& options);
  // From stored parameters (sizes equal, sigmas > 0, weights >= 0).
  static absl::StatusOr<Discretizer> FromParams(std::vector<double> means,
                                                std::vector<double> sigmas,
                                                std::vector<double> weights);

  int bins() const { return static_cast<int>(mean_.size()); }
  int Bin(double value) const;
  const std::vector<double>& means() const { return mean_; }
  const std::vector<double>& sigmas() const { return sigma_; }
  const std::vector<double>& weights() const { return weight_; }
  // Mean held-out log-likelihood per value of each tried cluster count
  // (index 0 = min_clusters; the last one tried did not improve unless it
  // is max_clusters); empty for a single bin.
  const std::vector<double>& cv_log_likelihood() const { return cv_; }

 private:
  std::vector<double> mean_, sigma_, weight_;
  std::vector<double> cv_;
};

}  // namespace percept::bln
