#include "core/pointwise/pointwise.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <random>
#include <thread>

#include <dlib/optimization.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace percept::pointwise {
namespace {

constexpr double kMinObjectiveDelta = 1e-7;
constexpr int kLbfgsMemory = 10;
constexpr int kMinPerClass = 1000;
constexpr double kFeatureStage = 0.3;

using Vector = dlib::matrix<double, 0, 1>;

std::string FormatDouble(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

absl::Status BadValue(const std::string& key, const std::string& value, absl::string_view what) {
  return absl::InvalidArgumentError(
      absl::StrCat("parameter '", key, "': '", value, "' is not ", what));
}

// Indices into `labels` (entries in [0, classes)), stratified by class.
std::vector<size_t> StratifiedSample(const std::vector<int32_t>& labels, int classes,
                                     int max_points, uint64_t seed) {
  std::vector<std::vector<size_t>> by_class(classes);
  for (size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] >= 0 && labels[i] < classes) by_class[labels[i]].push_back(i);
  }
  size_t total = 0;
  for (const auto& members : by_class) total += members.size();
  std::vector<size_t> chosen;
  if (total <= static_cast<size_t>(max_points)) {
    for (const auto& members : by_class)
      chosen.insert(chosen.end(), members.begin(), members.end());
  } else {
    std::mt19937_64 rng(seed);
    const double rate = static_cast<double>(max_points) / static_cast<double>(total);
    for (auto& members : by_class) {
      const size_t quota = std::min(
          members.size(),
          std::max<size_t>(std::llround(rate * static_cast<double>(members.size())), kMinPerClass));
      std::shuffle(members.begin(), members.end(), rng);
      chosen.insert(chosen.end(), members.begin(), members.begin() + quota);
    }
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

// The weighted softmax loss over standardized rows with a bias column:
// value and gradient of the parameters, a classes x (dim + 1) column-major
// matrix flattened into a dlib vector.
class Objective {
 public:
  Objective(Eigen::MatrixXd design, std::vector<int32_t> labels, Eigen::VectorXd row_weights,
            int classes, double l2)
      : design_(std::move(design)),
        labels_(std::move(labels)),
        row_weights_(std::move(row_weights)),
        classes_(classes),
        l2_(l2) {}

  double Value(const Vector& x) const {
    Evaluate(x);
    return cached_value_;
  }
  Vector Gradient(const Vector& x) const {
    Evaluate(x);
    return cached_gradient_;
  }

 private:
  void Evaluate(const Vector& x) const {
    if (cached_x_.size() == x.size() && cached_x_ == x) return;
    const Eigen::Index cols = design_.cols();
    const Eigen::Map<const Eigen::MatrixXd> w(&x(0), classes_, cols);
    const size_t rows = static_cast<size_t>(design_.rows());
    const size_t threads = std::clamp<size_t>(std::thread::hardware_concurrency(), 1,
                                              std::max<size_t>(1, rows / 4096));
    std::vector<double> losses(threads, 0.0);
    std::vector<Eigen::MatrixXd> gradients(threads);
    auto work = [&](size_t t) {
      const Eigen::Index begin = static_cast<Eigen::Index>(rows * t / threads);
      const Eigen::Index end = static_cast<Eigen::Index>(rows * (t + 1) / threads);
      const auto block = design_.middleRows(begin, end - begin);
      Eigen::MatrixXd scores = block * w.transpose();
      double loss = 0;
      for (Eigen::Index i = 0; i < scores.rows(); ++i) {
        auto row = scores.row(i);
        const double top = row.maxCoeff();
        row.array() = (row.array() - top).exp();
        const double sum = row.sum();
        const int y = labels_[begin + i];
        const double weight = row_weights_[begin + i];
        loss += weight * (std::log(sum) - std::log(std::max(row[y], 1e-300)));
        row *= weight / sum;
        row[y] -= weight;
      }
      losses[t] = loss;
      gradients[t].noalias() = scores.transpose() * block;
    };
    std::vector<std::thread> pool;
    for (size_t t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& thread : pool) thread.join();

    double loss = 0;
    Eigen::MatrixXd gradient = Eigen::MatrixXd::Zero(classes_, cols);
    for (size_t t = 0; t < threads; ++t) {
      loss += losses[t];
      gradient += gradients[t];
    }
    const double norm = 1.0 / row_weights_.sum();
    loss *= norm;
    gradient *= norm;
    const auto penalized = w.leftCols(cols - 1);
    loss += 0.5 * l2_ * penalized.squaredNorm();
    gradient.leftCols(cols - 1) += l2_ * penalized;

    cached_x_ = x;
    cached_value_ = loss;
    cached_gradient_.set_size(x.size());
    Eigen::Map<Eigen::MatrixXd>(&cached_gradient_(0), classes_, cols) = gradient;
  }

  Eigen::MatrixXd design_;  // standardized features, then a column of ones
  std::vector<int32_t> labels_;
  Eigen::VectorXd row_weights_;
  int classes_;
  double l2_;
  mutable Vector cached_x_, cached_gradient_;
  mutable double cached_value_ = 0;
};

// objective_delta_stop_strategy that also reports progress and stops on
// cancellation (dlib copies stop strategies, hence the pointer).
class ReportingStop {
 public:
  ReportingStop(const Options& options, const JobContext& job, double from, bool* cancelled)
      : inner_(kMinObjectiveDelta, static_cast<unsigned long>(options.max_iterations)),
        job_(&job),
        from_(from),
        max_iterations_(options.max_iterations),
        cancelled_(cancelled) {}

  template <typename T>
  bool should_continue_search(const T& x, double value, const T& gradient) {
    if (job_->cancel.Cancelled()) {
      *cancelled_ = true;
      return false;
    }
    job_->Report(
        "optimizing",
        from_ + (1 - from_) * std::min(1.0, static_cast<double>(iteration_) / max_iterations_),
        absl::StrCat("iteration ", iteration_, ", loss ", value));
    ++iteration_;
    return inner_.should_continue_search(x, value, gradient);
  }

 private:
  dlib::objective_delta_stop_strategy inner_;
  const JobContext* job_;
  double from_;
  int max_iterations_;
  int iteration_ = 0;
  bool* cancelled_;
};

absl::Status CheckClasses(const std::vector<std::string>& class_names) {
  if (class_names.empty()) return absl::InvalidArgumentError("class_names: no classes");
  return absl::OkStatus();
}

Eigen::VectorXd ClassWeights(const std::vector<int32_t>& labels, int classes,
                             const Options& options) {
  Eigen::VectorXd counts = Eigen::VectorXd::Zero(classes);
  for (int32_t y : labels) counts[y] += 1;
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(classes);
  if (!options.class_balanced) return weights;
  double mean = 0;
  for (int k = 0; k < classes; ++k) {
    weights[k] = counts[k] > 0 ? std::pow(counts[k], -options.balance_power) : 0;
    mean += weights[k] * counts[k];
  }
  mean /= static_cast<double>(labels.size());
  return weights / mean;
}

struct Fitted {
  Eigen::VectorXf mean, scale;
  Eigen::MatrixXf weights;
};

// Fits on rows that are already sampled and labeled in [0, classes).
absl::StatusOr<Fitted> Fit(const Eigen::MatrixXf& features, std::vector<int32_t> labels,
                           const std::vector<std::string>& class_names, const Options& options,
                           const JobContext& job, double from) {
  const int classes = static_cast<int>(class_names.size());
  const Eigen::Index rows = features.rows(), dim = features.cols();
  if (rows == 0) return absl::InvalidArgumentError("no labeled training points");

  const Eigen::VectorXd mean = features.cast<double>().colwise().mean().transpose();
  Eigen::VectorXd scale(dim);
  for (Eigen::Index j = 0; j < dim; ++j) {
    const double var = (features.col(j).cast<double>().array() - mean[j]).square().mean();
    scale[j] = var > 1e-12 ? 1.0 / std::sqrt(var) : 1.0;
  }
  Eigen::MatrixXd design(rows, dim + 1);
  design.leftCols(dim) = ((features.cast<double>().rowwise() - mean.transpose()).array().rowwise() *
                          scale.transpose().array())
                             .matrix();
  design.col(dim).setOnes();

  const Eigen::VectorXd class_weights = ClassWeights(labels, classes, options);
  Eigen::VectorXd row_weights(rows);
  for (Eigen::Index i = 0; i < rows; ++i) row_weights[i] = class_weights[labels[i]];

  const Objective objective(std::move(design), std::move(labels), std::move(row_weights), classes,
                            options.l2);
  Vector x(classes * (dim + 1));
  x = 0;
  bool cancelled = false;
  try {
    dlib::find_min(
        dlib::lbfgs_search_strategy(kLbfgsMemory), ReportingStop(options, job, from, &cancelled),
        [&](const Vector& v) { return objective.Value(v); },
        [&](const Vector& v) { return objective.Gradient(v); }, x, -1.0);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("L-BFGS failed: ", e.what()));
  }
  if (cancelled) return absl::CancelledError("training cancelled");
  job.Report("optimizing", 1.0, "done");

  return Fitted{mean.cast<float>(), scale.cast<float>(),
                Eigen::Map<const Eigen::MatrixXd>(&x(0), classes, dim + 1).cast<float>()};
}

}  // namespace

absl::Status Options::Validate() const {
  if (absl::Status status = features.Validate(); !status.ok()) return status;
  if (!(l2 >= 0 && std::isfinite(l2))) {
    return absl::InvalidArgumentError(absl::StrCat("l2: ", l2, " must be finite and >= 0"));
  }
  if (max_iterations < 1 || max_iterations > 100000) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_iterations: ", max_iterations, " is outside [1, 100000]"));
  }
  if (!(balance_power >= 0 && balance_power <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("balance_power: ", balance_power, " is outside [0, 1]"));
  }
  if (max_training_points < 10 || max_training_points > 100000000) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_training_points: ", max_training_points, " is outside [10, 1e8]"));
  }
  return absl::OkStatus();
}

absl::StatusOr<Options> Options::FromParameters(const std::map<std::string, std::string>& params) {
  Options o;
  for (const auto& [key, raw] : params) {
    const std::string value(absl::StripAsciiWhitespace(raw));
    bool ok = true;
    if (key == "l2") {
      ok = absl::SimpleAtod(value, &o.l2);
    } else if (key == "balance_power") {
      ok = absl::SimpleAtod(value, &o.balance_power);
    } else if (key == "ground_cell") {
      ok = absl::SimpleAtod(value, &o.features.ground_cell);
    } else if (key == "max_iterations") {
      ok = absl::SimpleAtoi(value, &o.max_iterations);
    } else if (key == "max_training_points") {
      ok = absl::SimpleAtoi(value, &o.max_training_points);
    } else if (key == "max_neighbours") {
      ok = absl::SimpleAtoi(value, &o.features.max_neighbours);
    } else if (key == "seed") {
      ok = absl::SimpleAtoi(value, &o.seed);
    } else if (key == "class_balanced") {
      ok = absl::SimpleAtob(value, &o.class_balanced);
      if (!ok) return BadValue(key, raw, "a boolean (true/false)");
    } else if (key == "radii") {
      o.features.radii.clear();
      for (absl::string_view part : absl::StrSplit(value, ',')) {
        double r = 0;
        if (!absl::SimpleAtod(absl::StripAsciiWhitespace(part), &r)) {
          return BadValue(key, raw, "a comma-separated list of numbers");
        }
        o.features.radii.push_back(r);
      }
    } else {
      return absl::InvalidArgumentError(absl::StrCat(
          "unknown parameter '", key,
          "' (known: l2, max_iterations, class_balanced, balance_power, max_training_points, "
          "seed, radii, max_neighbours, ground_cell)"));
    }
    if (!ok) return BadValue(key, raw, "a number");
  }
  if (absl::Status status = o.Validate(); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("parameter ", status.message()));
  }
  return o;
}

std::map<std::string, std::string> Options::ToParameters() const {
  std::vector<std::string> radii;
  for (double r : features.radii) radii.push_back(FormatDouble(r));
  return {{"l2", FormatDouble(l2)},
          {"max_iterations", std::to_string(max_iterations)},
          {"class_balanced", class_balanced ? "true" : "false"},
          {"balance_power", FormatDouble(balance_power)},
          {"max_training_points", std::to_string(max_training_points)},
          {"seed", std::to_string(seed)},
          {"radii", absl::StrJoin(radii, ",")},
          {"max_neighbours", std::to_string(features.max_neighbours)},
          {"ground_cell", FormatDouble(features.ground_cell)}};
}

Eigen::MatrixXf Model::Probabilities(const Eigen::MatrixXf& raw_features) const {
  const Eigen::Index dim = mean_.size();
  if (raw_features.cols() != dim || weights_.rows() == 0) return {};
  const Eigen::MatrixXf standardized =
      ((raw_features.rowwise() - mean_.transpose()).array().rowwise() * scale_.transpose().array())
          .matrix();
  Eigen::MatrixXf scores = standardized * weights_.leftCols(dim).transpose();
  scores.rowwise() += weights_.col(dim).transpose();
  for (Eigen::Index i = 0; i < scores.rows(); ++i) {
    auto row = scores.row(i);
    row.array() = (row.array() - row.maxCoeff()).exp();
    row /= row.sum();
  }
  return scores;
}

void Model::ToProto(v1::PointwiseParams* message) const {
  message->Clear();
  features::ToProto(features_, message->mutable_features());
  message->set_feature_dim(static_cast<uint32_t>(mean_.size()));
  message->mutable_feature_mean()->Add(mean_.data(), mean_.data() + mean_.size());
  message->mutable_feature_scale()->Add(scale_.data(), scale_.data() + scale_.size());
  for (Eigen::Index k = 0; k < weights_.rows(); ++k) {
    for (Eigen::Index j = 0; j < weights_.cols(); ++j) message->add_weights(weights_(k, j));
  }
}

absl::StatusOr<Model> Model::FromProto(const v1::PointwiseParams& message,
                                       const std::vector<std::string>& class_names) {
  absl::StatusOr<features::FeatureOptions> features = features::FromProto(message.features());
  if (!features.ok()) return features.status();
  const int dim = features::FeatureDim(*features);
  if (message.feature_dim() != static_cast<uint32_t>(dim)) {
    return absl::InvalidArgumentError(absl::StrCat("pointwise.feature_dim: ", message.feature_dim(),
                                                   " but the features give ", dim));
  }
  if (message.feature_mean_size() != dim || message.feature_scale_size() != dim) {
    return absl::InvalidArgumentError(
        absl::StrCat("pointwise.feature_mean/feature_scale: ", message.feature_mean_size(), "/",
                     message.feature_scale_size(), " values, expected ", dim));
  }
  const int weights = message.weights_size();
  if (weights == 0 || weights % (dim + 1) != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("pointwise.weights: ", weights,
                     " values is not a multiple of feature_dim + 1 = ", dim + 1));
  }
  const int classes = weights / (dim + 1);
  if (!class_names.empty() && static_cast<int>(class_names.size()) != classes) {
    return absl::InvalidArgumentError(absl::StrCat("pointwise.weights: ", classes, " classes but ",
                                                   class_names.size(), " class names"));
  }
  const auto finite = [](const auto& values) {
    return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
  };
  if (!finite(message.feature_mean()) || !finite(message.feature_scale()) ||
      !finite(message.weights())) {
    return absl::InvalidArgumentError("pointwise: non-finite mean, scale or weight");
  }

  Model model;
  model.features_ = *std::move(features);
  model.class_names_ = class_names;
  for (int k = static_cast<int>(class_names.size()); k < classes; ++k) {
    model.class_names_.push_back(std::to_string(k));
  }
  model.mean_ = Eigen::Map<const Eigen::VectorXf>(message.feature_mean().data(), dim);
  model.scale_ = Eigen::Map<const Eigen::VectorXf>(message.feature_scale().data(), dim);
  model.weights_ =
      Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          message.weights().data(), classes, dim + 1);
  return model;
}

absl::StatusOr<Model> TrainOnFeatures(const Eigen::MatrixXf& features,
                                      const std::vector<int32_t>& labels,
                                      const std::vector<std::string>& class_names,
                                      const Options& options, const JobContext& job) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  if (absl::Status status = CheckClasses(class_names); !status.ok()) return status;
  if (features.cols() != features::FeatureDim(options.features)) {
    return absl::InvalidArgumentError(absl::StrCat("features: ", features.cols(),
                                                   " columns, the options give ",
                                                   features::FeatureDim(options.features)));
  }
  const int classes = static_cast<int>(class_names.size());
  if (absl::Status status =
          cloud::CheckClassLabels(labels, static_cast<size_t>(features.rows()), classes, "labels");
      !status.ok()) {
    return status;
  }
  const std::vector<size_t> rows =
      StratifiedSample(labels, classes, options.max_training_points, options.seed);
  Eigen::MatrixXf sampled(static_cast<Eigen::Index>(rows.size()), features.cols());
  std::vector<int32_t> sampled_labels(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    sampled.row(static_cast<Eigen::Index>(i)) = features.row(static_cast<Eigen::Index>(rows[i]));
    sampled_labels[i] = labels[rows[i]];
  }
  absl::StatusOr<Fitted> fitted =
      Fit(sampled, std::move(sampled_labels), class_names, options, job, 0.0);
  if (!fitted.ok()) return fitted.status();
  return Model(class_names, options.features, std::move(fitted->mean), std::move(fitted->scale),
               std::move(fitted->weights));
}

absl::StatusOr<Model> Train(const std::vector<cloud::LabeledCloud>& data,
                            const std::vector<std::string>& class_names, const Options& options,
                            const JobContext& job) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  if (absl::Status status = CheckClasses(class_names); !status.ok()) return status;
  const int classes = static_cast<int>(class_names.size());

  // Labels of the finite points of every cloud, concatenated, to sample from.
  std::vector<cloud::Points> finite_points(data.size());
  std::vector<int32_t> all_labels;
  std::vector<size_t> cloud_start;
  for (size_t c = 0; c < data.size(); ++c) {
    const auto& item = data[c];
    const std::string source = item.source.empty() ? absl::StrCat("cloud #", c) : item.source;
    if (absl::Status status =
            cloud::CheckClassLabels(item.labels, item.cloud.size(), classes, source);
        !status.ok()) {
      return status;
    }
    absl::StatusOr<cloud::Points> points = cloud::ReadPoints(item.cloud);
    if (!points.ok())
      return absl::InvalidArgumentError(absl::StrCat(source, ": ", points.status().message()));
    cloud_start.push_back(all_labels.size());
    for (uint32_t i : cloud::FiniteIndices(*points)) {
      finite_points[c].push_back((*points)[i]);
      all_labels.push_back(item.labels[i]);
    }
  }
  cloud_start.push_back(all_labels.size());
  const std::vector<size_t> rows =
      StratifiedSample(all_labels, classes, options.max_training_points, options.seed);

  const int dim = features::FeatureDim(options.features);
  Eigen::MatrixXf sampled(static_cast<Eigen::Index>(rows.size()), dim);
  std::vector<int32_t> sampled_labels(rows.size());
  size_t next = 0;
  for (size_t c = 0; c < data.size(); ++c) {
    if (job.cancel.Cancelled()) return absl::CancelledError("training cancelled");
    job.Report("features",
               kFeatureStage * static_cast<double>(c) / static_cast<double>(data.size()),
               absl::StrCat("features of cloud ", c + 1, " of ", data.size()));
    if (next == rows.size() || rows[next] >= cloud_start[c + 1]) continue;
    absl::StatusOr<Eigen::MatrixXf> f =
        features::ComputeFeatures(finite_points[c], options.features, job.cancel);
    if (!f.ok()) return f.status();
    for (; next < rows.size() && rows[next] < cloud_start[c + 1]; ++next) {
      sampled.row(static_cast<Eigen::Index>(next)) =
          f->row(static_cast<Eigen::Index>(rows[next] - cloud_start[c]));
      sampled_labels[next] = all_labels[rows[next]];
    }
    finite_points[c] = {};
  }
  absl::StatusOr<Fitted> fitted =
      Fit(sampled, std::move(sampled_labels), class_names, options, job, kFeatureStage);
  if (!fitted.ok()) return fitted.status();
  return Model(class_names, options.features, std::move(fitted->mean), std::move(fitted->scale),
               std::move(fitted->weights));
}

absl::StatusOr<Labeling> Label(const Model& model, const cloud::PointCloud& cloud,
                               const CancelToken& cancel) {
  if (model.num_classes() == 0) return absl::FailedPreconditionError("model has no classes");
  absl::StatusOr<cloud::Points> points = cloud::ReadPoints(cloud);
  if (!points.ok()) return points.status();
  const std::vector<uint32_t> finite = cloud::FiniteIndices(*points);
  cloud::Points subset;
  subset.reserve(finite.size());
  for (uint32_t i : finite) subset.push_back((*points)[i]);

  absl::StatusOr<Eigen::MatrixXf> f =
      features::ComputeFeatures(subset, model.feature_options(), cancel);
  if (!f.ok()) return f.status();
  if (cancel.Cancelled()) return absl::CancelledError("labeling cancelled");
  const Eigen::MatrixXf probabilities = model.Probabilities(*f);

  Labeling labeling;
  labeling.labels.assign(points->size(), -1);
  labeling.confidence.assign(points->size(), 0.0f);
  for (size_t j = 0; j < finite.size(); ++j) {
    Eigen::Index best = 0;
    labeling.confidence[finite[j]] =
        probabilities.row(static_cast<Eigen::Index>(j)).maxCoeff(&best);
    labeling.labels[finite[j]] = static_cast<int32_t>(best);
  }
  return labeling;
}

}  // namespace percept::pointwise
