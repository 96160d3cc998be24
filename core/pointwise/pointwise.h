// The pointwise model kind: per-point features (core/features) and a
// multinomial logistic regression trained by L-BFGS with an L2 penalty and,
// by default, class-balanced weights. It is the AMN without its edges: the
// baseline the amn kind must beat (amn issue), and the first kind served.
#pragma once

#include <map>
#include <string>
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
  double l2 = 1e-4;            // Penalty on the weights (not the bias).
  int max_iterations = 300;    // L-BFGS iterations.
  bool class_balanced = true;  // Weight each class by 1 / its frequency.
  // Training points drawn at most (stratified by class) per training run.
  int max_training_points = 300000;
  uint64_t seed = 1;

  absl::Status Validate() const;  // Names the first bad field.
  // From TrainRequest.parameters: l2, max_iterations, class_balanced,
  // max_training_points, seed, radii (comma-separated), max_neighbours,
  // ground_cell. Unknown keys and unparsable values are errors naming the key.
  static absl::StatusOr<Options> FromParameters(const std::map<std::string, std::string>& params);
  std::map<std::string, std::string> ToParameters() const;
};

class Model {
 public:
  Model() = default;

  const std::vector<std::string>& class_names() const { return class_names_; }
  const features::FeatureOptions& feature_options() const { return features_; }

  // Class probabilities for rows of standardized-or-raw features (raw: the
  // model standardizes). Rows = points, columns = classes.
  Eigen::MatrixXf Probabilities(const Eigen::MatrixXf& raw_features) const;

  void ToProto(v1::PointwiseParams* message) const;
  static absl::StatusOr<Model> FromProto(const v1::PointwiseParams& message);

 private:
  friend absl::StatusOr<Model> Train(const std::vector<cloud::LabeledCloud>&,
                                     const std::vector<std::string>&, const Options&,
                                     const JobContext&);
  std::vector<std::string> class_names_;
  features::FeatureOptions features_;
  Eigen::VectorXf mean_, scale_;
  Eigen::MatrixXf weights_;  // classes x (dim + 1), last column bias.
};

// Learns from labeled clouds (labels index `class_names`; -1 ignored).
// Reports stages "features" and "optimizing"; returns CANCELLED if cancelled.
absl::StatusOr<Model> Train(const std::vector<cloud::LabeledCloud>& data,
                            const std::vector<std::string>& class_names,
                            const Options& options, const JobContext& job = {});

struct Labeling {
  std::vector<int32_t> labels;    // Per point; -1 for non-finite points.
  std::vector<float> confidence;  // Probability of the chosen class; 0 for -1.
};

absl::StatusOr<Labeling> Label(const Model& model, const cloud::PointCloud& cloud,
                               const CancelToken& cancel = {});

}  // namespace percept::pointwise
