#include "core/bln/discretizer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>

#include <opencv2/ml.hpp>

#include "absl/strings/str_cat.h"

namespace percept::bln {
namespace {

struct Mixture {
  std::vector<double> mean, sigma, weight;
};

double LogDensity(const Mixture& m, double x) {
  double best = -1e300;
  std::vector<double> terms;
  for (size_t k = 0; k < m.mean.size(); ++k) {
    const double z = (x - m.mean[k]) / m.sigma[k];
    terms.push_back(std::log(std::max(m.weight[k], 1e-300)) - 0.5 * z * z -
                    std::log(m.sigma[k] * std::sqrt(2 * M_PI)));
    best = std::max(best, terms.back());
  }
  double sum = 0;
  for (double t : terms) sum += std::exp(t - best);
  return best + std::log(sum);
}

// One EM fit; sigmas floored at `floor` (repeated values would collapse a
// component onto a point). Components sorted by mean.
absl::StatusOr<Mixture> FitMixture(const std::vector<double>& values, int k, double floor,
                                   int iterations) {
  cv::Mat samples(static_cast<int>(values.size()), 1, CV_64F);
  for (size_t i = 0; i < values.size(); ++i) samples.at<double>(static_cast<int>(i)) = values[i];
  auto em = cv::ml::EM::create();
  em->setClustersNumber(k);
  em->setCovarianceMatrixType(cv::ml::EM::COV_MAT_DIAGONAL);
  em->setTermCriteria(
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, iterations, 1e-5));
  cv::theRNG().state = 0x12345;  // EM's k-means initialization: reproducible fits.
  if (!em->trainEM(samples)) return absl::InternalError("EM did not converge");
  const cv::Mat means = em->getMeans(), weights = em->getWeights();
  std::vector<cv::Mat> covs;
  em->getCovs(covs);
  std::vector<int> order(k);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return means.at<double>(a, 0) < means.at<double>(b, 0); });
  Mixture m;
  for (int j : order) {
    m.mean.push_back(means.at<double>(j, 0));
    m.sigma.push_back(std::max(std::sqrt(std::max(covs[j].at<double>(0, 0), 0.0)), floor));
    m.weight.push_back(weights.at<double>(0, j));
  }
  return m;
}

}  // namespace

absl::Status DiscretizerOptions::Validate() const {
  if (min_clusters < 1 || max_clusters < min_clusters)
    return absl::InvalidArgumentError("min_clusters: needs 1 <= min_clusters <= max_clusters");
  if (folds < 2) return absl::InvalidArgumentError("folds: must be >= 2");
  if (max_iterations < 1) return absl::InvalidArgumentError("max_iterations: must be >= 1");
  if (max_values < 20) return absl::InvalidArgumentError("max_values: must be >= 20");
  return absl::OkStatus();
}

absl::StatusOr<Discretizer> Discretizer::Fit(const std::vector<double>& all,
                                             const DiscretizerOptions& o) {
  if (auto s = o.Validate(); !s.ok()) return s;
  std::vector<double> values;
  const size_t stride = std::max<size_t>(1, (all.size() + o.max_values - 1) / o.max_values);
  for (size_t i = 0; i < all.size(); i += stride) values.push_back(all[i]);
  if (values.empty()) return absl::InvalidArgumentError("no values to discretize");
  if (!std::all_of(all.begin(), all.end(), [](double v) { return std::isfinite(v); }))
    return absl::InvalidArgumentError("a value to discretize is not finite");
  const std::set<double> distinct(values.begin(), values.end());
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
  double var = 0;
  for (double v : values) var += (v - mean) * (v - mean);
  const double spread = std::sqrt(var / values.size());
  const double floor = std::max(1e-3 * spread, 1e-12);
  Discretizer d;
  const int max_k = std::min<int>(o.max_clusters, static_cast<int>(distinct.size()));
  if (distinct.size() < 2 || max_k < o.min_clusters ||
      static_cast<int>(values.size()) < 2 * o.folds) {
    d.mean_ = {mean};
    d.sigma_ = {std::max(spread, floor)};
    d.weight_ = {1.0};
    return d;
  }
  std::vector<int> fold(values.size());
  for (size_t i = 0; i < fold.size(); ++i) fold[i] = static_cast<int>(i % o.folds);
  std::shuffle(fold.begin(), fold.end(), std::mt19937_64(o.seed));
  // As WEKA's EM: add clusters while the held-out log-likelihood per value
  // still grows (by more than kMinGain nats per value).
  constexpr double kMinGain = 0.02;
  int best_k = o.min_clusters;
  for (int k = o.min_clusters; k <= max_k; ++k) {
    double total = 0;
    for (int f = 0; f < o.folds; ++f) {
      std::vector<double> train, test;
      for (size_t i = 0; i < values.size(); ++i) (fold[i] == f ? test : train).push_back(values[i]);
      const int kk =
          std::min<int>(k, static_cast<int>(std::set<double>(train.begin(), train.end()).size()));
      auto m = FitMixture(train, std::max(1, kk), floor, o.max_iterations);
      if (!m.ok()) return m.status();
      for (double v : test) total += LogDensity(*m, v);
    }
    d.cv_.push_back(total / static_cast<double>(values.size()));
    if (k > o.min_clusters && d.cv_.back() <= d.cv_[d.cv_.size() - 2] + kMinGain) break;
    best_k = k;
  }
  auto m = FitMixture(values, best_k, floor, o.max_iterations);
  if (!m.ok()) return m.status();
  d.mean_ = std::move(m->mean);
  d.sigma_ = std::move(m->sigma);
  d.weight_ = std::move(m->weight);
  return d;
}

absl::StatusOr<Discretizer> Discretizer::FromParams(std::vector<double> means,
                                                    std::vector<double> sigmas,
                                                    std::vector<double> weights) {
  if (means.empty() || means.size() != sigmas.size() || means.size() != weights.size())
    return absl::InvalidArgumentError("discretizer: means, sigmas and weights differ in size");
  for (size_t k = 0; k < means.size(); ++k) {
    if (!std::isfinite(means[k]) || !(sigmas[k] > 0) || !(weights[k] >= 0))
      return absl::InvalidArgumentError(absl::StrCat("discretizer: bad component ", k));
  }
  Discretizer d;
  d.mean_ = std::move(means);
  d.sigma_ = std::move(sigmas);
  d.weight_ = std::move(weights);
  return d;
}

int Discretizer::Bin(double value) const {
  int best = 0;
  double best_score = -1e300;
  for (size_t k = 0; k < mean_.size(); ++k) {
    const double z = (value - mean_[k]) / sigma_[k];
    const double score = std::log(std::max(weight_[k], 1e-300)) - 0.5 * z * z - std::log(sigma_[k]);
    if (score > best_score) best_score = score, best = static_cast<int>(k);
  }
  return best;
}

}  // namespace percept::bln
