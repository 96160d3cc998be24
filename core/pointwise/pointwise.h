// The pointwise model kind: per-point features (core/features) and a
// multinomial logistic regression trained by L-BFGS with an L2 penalty and,
// by default, class-balanced weights. It is the AMN without its edges: the
// baseline the amn kind must beat (amn issue), and the first kind served.
//
// Training minimizes the weighted mean negative log-likelihood of the
// softmax over standardized features plus l2 / 2 * |W|^2 (biases are not
// penalized), with dlib's L-BFGS (find_min, lbfgs_search_strategy,
// objective_delta_stop_strategy) and the analytic gradient, evaluated on all
// hardware threads.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/label_map.h"
#include "core/features/point_features.h"
#include "percept/v1/model.pb.h"

namespace percept::pointwise {

struct Options {
  features::FeatureOptions features;
  // Penalty on the weights (not the biases) relative to the mean loss; >= 0.
  double l2 = 1e-4;
  // L-BFGS iterations at most, in [1, 100000]; training also stops when the
  // objective improves by less than 1e-7 in one iteration.
  int max_iterations = 300;
  // Weight each class's points by count^-balance_power, normalized to a
  // mean weight of 1: power 1 is fully balanced (every class weighs alike),
  // 0 is unweighted (as class_balanced = false). The default 0.5 keeps the
  // rare classes found without giving away the common ones: leave-one-file-
  // out on the seven Oakland part-3 scans, overall accuracy / macro F1 /
  // wire and pole recall are 0.969 / 0.802 / 0.54 / 0.46 at power 0,
  // 0.966 / 0.803 / 0.72 / 0.64 at 0.5, and 0.944 / 0.722 / 0.81 / 0.76 at 1.
  bool class_balanced = true;
  double balance_power = 0.5;  // In [0, 1]; used when class_balanced.
  // Training points drawn at most per run, in [10, 10^8]: stratified by
  // class (every class keeps the same share of its points, but at least
  // min(its count, 1000)), reproducible for a given seed.
  int max_training_points = 300000;
  uint64_t seed = 1;

  absl::Status Validate() const;  // Names the first bad field.
  // From TrainRequest.parameters: l2, max_iterations, class_balanced
  // (true/false), balance_power, max_training_points, seed, radii
  // (comma-separated metres), max_neighbours, ground_cell. Missing keys keep
  // their defaults; unknown keys and unparsable or out-of-range values are
  // INVALID_ARGUMENT errors naming the key.
  static absl::StatusOr<Options> FromParameters(const std::map<std::string, std::string>& params);
  // Every key above, so that FromParameters(ToParameters()) is the identity.
  std::map<std::string, std::string> ToParameters() const;
};

class Model {
 public:
  Model() = default;

  const std::vector<std::string>& class_names() const { return class_names_; }
  int num_classes() const { return static_cast<int>(class_names_.size()); }
  const features::FeatureOptions& feature_options() const { return features_; }

  // Class probabilities for rows of raw features (as ComputeFeatures gives
  // them; the model standardizes). Rows = points, columns = classes. Empty
  // when the column count is not the model's feature dimension.
  Eigen::MatrixXf Probabilities(const Eigen::MatrixXf& raw_features) const;

  // The class names are not part of PointwiseParams (the stored Model keeps
  // them in its label map): pass them to FromProto. With none given the
  // classes are named "0", "1", ... FromProto checks every size (feature
  // dimension against the feature options, mean, scale, weights against
  // the class count) and that every value is finite; it never crashes on a
  // corrupt message.
  void ToProto(v1::PointwiseParams* message) const;
  static absl::StatusOr<Model> FromProto(const v1::PointwiseParams& message,
                                         const std::vector<std::string>& class_names = {});

 private:
  friend absl::StatusOr<Model> Train(const std::vector<cloud::LabeledCloud>&,
                                     const std::vector<std::string>&, const Options&,
                                     const JobContext&);
  friend absl::StatusOr<Model> TrainOnFeatures(const Eigen::MatrixXf&, const std::vector<int32_t>&,
                                               const std::vector<std::string>&, const Options&,
                                               const JobContext&);
  Model(std::vector<std::string> class_names, features::FeatureOptions features,
        Eigen::VectorXf mean, Eigen::VectorXf scale, Eigen::MatrixXf weights)
      : class_names_(std::move(class_names)),
        features_(std::move(features)),
        mean_(std::move(mean)),
        scale_(std::move(scale)),
        weights_(std::move(weights)) {}

  std::vector<std::string> class_names_;
  features::FeatureOptions features_;
  Eigen::VectorXf mean_, scale_;  // standardized = (raw - mean) * scale
  Eigen::MatrixXf weights_;       // classes x (dim + 1), last column bias.
};

// Learns from labeled clouds (labels index `class_names`; -1 ignored;
// non-finite points skipped). Reports stage "features" (fraction 0 to 0.3)
// then "optimizing" once per L-BFGS iteration (0.3 to 1); returns CANCELLED
// if cancelled, INVALID_ARGUMENT for bad options, a label outside
// [-1, classes) or a label count that differs from the cloud's size.
absl::StatusOr<Model> Train(const std::vector<cloud::LabeledCloud>& data,
                            const std::vector<std::string>& class_names, const Options& options,
                            const JobContext& job = {});

// The same on precomputed features (rows of ComputeFeatures with
// options.features), e.g. for the amn kind or for experiments. Reports
// "optimizing" from 0 to 1.
absl::StatusOr<Model> TrainOnFeatures(const Eigen::MatrixXf& features,
                                      const std::vector<int32_t>& labels,
                                      const std::vector<std::string>& class_names,
                                      const Options& options, const JobContext& job = {});

struct Labeling {
  std::vector<int32_t> labels;    // Per point; -1 for non-finite points.
  std::vector<float> confidence;  // Probability of the chosen class; 0 for -1.
};

// Features on the finite points, then the most probable class.
absl::StatusOr<Labeling> Label(const Model& model, const cloud::PointCloud& cloud,
                               const CancelToken& cancel = {});

}  // namespace percept::pointwise
