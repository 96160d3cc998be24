// A cascade of boosted classifiers of CARTs over Haar features (cascade
// paper, sections IV-C and IV-D) and its trainer.
//
// A window of the base size passes stage s when the sum of its trees'
// leaf values is >= the stage threshold; it is a detection when it passes
// every stage. A tree routes a window left when its node's feature value
// (haar.h, variance-normalised) is < the node threshold. Node children
// follow OpenCV's cascade format: > 0 the index of another node of the
// tree, <= 0 the leaf -child. So a Cascade maps one to one onto OpenCV's
// cascade XML (opencv_xml.h).
//
// Training (TrainCascade): Gentle AdaBoost per stage over CARTs fitted by
// weighted least squares or by misclassification purity (the paper), until
// the stage keeps min_hit_rate of the positives at max_false_alarm of the
// negatives; the next stage trains on the positives that pass and on
// negatives bootstrapped from the negative images: windows that pass the
// cascade so far, found by running the detector over the images'
// scale pyramid. Feature values per stage are computed once and presorted;
// the feature search is split over `threads`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/localize/haar.h"

namespace percept::localize {

struct TreeNode {
  int feature = 0;  // Index into Cascade::features.
  float threshold = 0;
  int left = 0, right = 0;  // > 0: node index in the tree; <= 0: leaf -value.
};

struct Tree {
  std::vector<TreeNode> nodes;  // nodes[0] is the root.
  std::vector<float> leaves;
  float Evaluate(const IntegralImages& ii, const std::vector<HaarFeature>& features, int ox, int oy,
                 float norm) const;
};

struct Stage {
  std::vector<Tree> trees;
  float threshold = 0;
};

struct Cascade {
  std::string name;                   // Class (and modality), e.g. "chair/depth".
  int width = 0, height = 0;          // Base window, pixels.
  std::vector<HaarFeature> features;  // Only the features the trees use.
  std::vector<Stage> stages;

  // Checks sizes and every index: INVALID_ARGUMENT naming what is wrong.
  absl::Status Validate() const;
  // Stages the window at (ox, oy) of `ii` passes (stages.size(): detected;
  // 0 also for windows of too little contrast, as OpenCV).
  int Passes(const IntegralImages& ii, int ox, int oy) const;
  // cv::CascadeClassifier's runAt: 1 detected, -1 too little contrast,
  // -s rejected by stage s (0 for stage 0, after which OpenCV's sliding
  // window skips the next position).
  int Run(const IntegralImages& ii, int ox, int oy) const;
  bool Detects(const IntegralImages& ii, int ox, int oy) const {
    return Passes(ii, ox, oy) == static_cast<int>(stages.size());
  }
  bool HasTilted() const;
};

enum class SplitCriterion {
  kSquaredError,      // Gentle AdaBoost's weighted least-squares fit.
  kMisclassification  // The paper's purity measure: weighted misclassification.
};

struct TrainOptions {
  int width = 20, height = 20;    // Base window; positives must have this size.
  int max_stages = 20;            // [1, 100].
  double min_hit_rate = 0.995;    // Per stage, (0.5, 1].
  double max_false_alarm = 0.5;   // Per stage, (0, 1).
  int max_trees_per_stage = 100;  // [1, 10000].
  int splits = 2;                 // Internal nodes per CART, [1, 16] (1: a stump).
  SplitCriterion criterion = SplitCriterion::kSquaredError;
  double negatives_per_positive = 2.0;  // Negatives per stage / positives, (0, 100].
  // Features evaluated per stage: a random subset of the full basis set
  // over the base window (0: all of them).
  int features_per_stage = 6000;
  bool tilted = true;  // Include the 45-degree features.
  // Training stops when the bootstrap finds fewer negatives than needed
  // after scanning every negative image (the cascade's false-alarm rate
  // is then below what the images can show), or the estimated false-alarm
  // rate of the cascade falls below this.
  double target_false_alarm = 1e-6;
  // Bootstrap: scale pyramid of the negative images (as the detector).
  double scale_factor = 1.2;  // > 1.
  int threads = 2;            // [1, 64].
  uint64_t seed = 1;

  absl::Status Validate() const;
};

// An image windows are bootstrapped from, with the rects windows must not
// overlap (instances of the class in a scan that also holds others).
struct NegativeImage {
  cv::Mat image;  // CV_8UC1.
  std::vector<cv::Rect> exclude;
};

struct StageReport {
  int trees = 0;
  double hit_rate = 0, false_alarm = 0;  // On the stage's training samples.
  int negatives = 0;
  double cascade_false_alarm = 0;  // Estimated before the stage: windows passing / scanned.
  double seconds = 0;
  double bootstrap_seconds = 0;
};

struct TrainReport {
  std::vector<StageReport> stages;
  int features_total = 0;  // Size of the basis set over the base window.
  int positives = 0;
  std::string stop_reason;
  double seconds = 0;
};

// Positives: CV_8UC1 patches of options.width x options.height.
// INVALID_ARGUMENT for bad options or patches, CANCELLED when cancelled.
absl::StatusOr<Cascade> TrainCascade(const std::vector<cv::Mat>& positives,
                                     const std::vector<NegativeImage>& negatives,
                                     const TrainOptions& options, const JobContext& job,
                                     TrainReport* report = nullptr);

// One boosted stage on fixed samples (Gentle AdaBoost over CARTs), the
// building block of TrainCascade, exposed for tests: the stage's trees with
// threshold 0 and the training error of sign(sum) after each round.
struct BoostResult {
  Stage stage;
  std::vector<double> training_error;  // Share misclassified after round t.
};
BoostResult Boost(const std::vector<IntegralImages>& samples, const std::vector<int>& labels,
                  const std::vector<HaarFeature>& features, int rounds, int splits,
                  SplitCriterion criterion, int threads);

}  // namespace percept::localize
