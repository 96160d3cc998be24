#include "core/amn/amn.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "core/learn/max_margin.h"

namespace percept::amn {

using learn::RowMatrixXf;

namespace {

constexpr float kProbabilityFloor = 0.01f;
// Verticality is feature 3 of a scale block (core/features); the first block.
constexpr Eigen::Index kVerticalityColumn = 3;
constexpr double kFeatureStage = 0.3, kForestStage = 0.45, kNetworkStage = 0.5;

using Clock = std::chrono::steady_clock;

std::string FormatDouble(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

absl::Status OutOfRange(absl::string_view name, double value, double low, double high) {
  return absl::InvalidArgumentError(
      absl::StrCat(name, ": ", value, " is outside [", low, ", ", high, "]"));
}

// Standardized raw features.
Eigen::MatrixXf Standardize(const Eigen::MatrixXf& raw, const Eigen::VectorXf& mean,
                            const Eigen::VectorXf& scale) {
  return ((raw.rowwise() - mean.transpose()).array().rowwise() * scale.transpose().array())
      .matrix();
}

// Node features of layout version 1: bias, log votes, standardized features.
RowMatrixXf NodeFeatures(const Eigen::MatrixXf& votes, const Eigen::MatrixXf& raw, bool with_raw,
                         const Eigen::VectorXf& mean, const Eigen::VectorXf& scale) {
  const Eigen::Index n = votes.rows(), k = votes.cols(), d = with_raw ? raw.cols() : 0;
  RowMatrixXf x(n, 1 + k + d);
  x.col(0).setOnes();
  x.middleCols(1, k) = (votes.array() + kProbabilityFloor).log().matrix();
  if (with_raw) x.rightCols(d) = Standardize(raw, mean, scale);
  return x;
}

// Edge features of layout version 1 (amn.h), all in [0, 1].
RowMatrixXf EdgeFeatures(const Neighbourhood& graph, const Eigen::MatrixXf& votes,
                         const Eigen::MatrixXf& raw) {
  const Eigen::MatrixXf root = votes.array().sqrt().matrix();
  RowMatrixXf x(static_cast<Eigen::Index>(graph.edges.size()), kEdgeFeatures);
  for (size_t e = 0; e < graph.edges.size(); ++e) {
    const auto [i, j] = graph.edges[e];
    const auto r = static_cast<Eigen::Index>(e);
    const float spacing = 0.5f * (graph.spacing[i] + graph.spacing[j]);
    x(r, 0) = 1.0f;
    x(r, 1) = std::clamp(1.0f - std::abs(raw(i, kVerticalityColumn) - raw(j, kVerticalityColumn)),
                         0.0f, 1.0f);
    x(r, 2) = std::clamp(root.row(i).dot(root.row(j)), 0.0f, 1.0f);
    x(r, 3) = spacing > 0 ? std::exp(-graph.length[e] / spacing) : 1.0f;
  }
  return x;
}

// One training cloud's labeled points.
struct TrainingCloud {
  cloud::Points points;
  std::vector<int32_t> labels;
  Eigen::MatrixXf features;   // Rows of the labeled points.
  std::vector<uint8_t> fold;  // 0 or 1 per labeled point.
  Eigen::MatrixXf votes;      // Out-of-fold forest votes.
};

uint8_t FoldOf(const Eigen::Vector3f& p, double tile) {
  const auto tx = static_cast<int64_t>(std::floor(p.x() / tile));
  const auto ty = static_cast<int64_t>(std::floor(p.y() / tile));
  return static_cast<uint8_t>(((tx + ty) % 2 + 2) % 2);
}

absl::StatusOr<TrainingCloud> Prepare(const cloud::LabeledCloud& item, const std::string& source,
                                      int classes, const Options& options,
                                      const CancelToken& cancel) {
  if (absl::Status status =
          cloud::CheckClassLabels(item.labels, item.cloud.size(), classes, source);
      !status.ok()) {
    return status;
  }
  absl::StatusOr<cloud::Points> points = cloud::ReadPoints(item.cloud);
  if (!points.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": ", points.status().message()));
  }
  cloud::Points finite;
  std::vector<int32_t> finite_labels;
  for (uint32_t i : cloud::FiniteIndices(*points)) {
    finite.push_back((*points)[i]);
    finite_labels.push_back(item.labels[i]);
  }
  TrainingCloud result;
  if (finite.empty()) return result;
  absl::StatusOr<Eigen::MatrixXf> features =
      features::ComputeFeatures(finite, options.features, cancel);
  if (!features.ok()) return features.status();
  std::vector<Eigen::Index> rows;
  for (size_t i = 0; i < finite.size(); ++i) {
    if (finite_labels[i] < 0) continue;
    rows.push_back(static_cast<Eigen::Index>(i));
    result.points.push_back(finite[i]);
    result.labels.push_back(finite_labels[i]);
    result.fold.push_back(FoldOf(finite[i], options.fold_tile));
  }
  result.features = (*features)(rows, Eigen::all);
  return result;
}

// Rows (cloud, row) of fold `fold`, at most `per_class` of each class.
std::vector<std::pair<size_t, Eigen::Index>> SampleFold(const std::vector<TrainingCloud>& clouds,
                                                        int classes, uint8_t fold, int per_class,
                                                        uint64_t seed) {
  std::vector<std::vector<std::pair<size_t, Eigen::Index>>> by_class(classes);
  for (size_t c = 0; c < clouds.size(); ++c) {
    for (size_t i = 0; i < clouds[c].labels.size(); ++i) {
      if (clouds[c].fold[i] == fold) {
        by_class[clouds[c].labels[i]].emplace_back(c, static_cast<Eigen::Index>(i));
      }
    }
  }
  std::mt19937_64 rng(seed + fold);
  std::vector<std::pair<size_t, Eigen::Index>> chosen;
  for (auto& members : by_class) {
    std::shuffle(members.begin(), members.end(), rng);
    const size_t take = std::min(members.size(), static_cast<size_t>(per_class));
    chosen.insert(chosen.end(), members.begin(),
                  members.begin() + static_cast<std::ptrdiff_t>(take));
  }
  return chosen;
}

absl::StatusOr<Forest> TrainFoldForest(const std::vector<TrainingCloud>& clouds, int classes,
                                       uint8_t fold, const Options& options) {
  const auto rows = SampleFold(clouds, classes, fold, options.samples_per_class, options.seed);
  if (rows.empty()) return absl::NotFoundError("empty fold");
  Eigen::MatrixXf x(static_cast<Eigen::Index>(rows.size()), clouds[rows[0].first].features.cols());
  std::vector<int32_t> y(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    x.row(static_cast<Eigen::Index>(r)) = clouds[rows[r].first].features.row(rows[r].second);
    y[r] = clouds[rows[r].first].labels[static_cast<size_t>(rows[r].second)];
  }
  ForestOptions forest = options.forest;
  forest.seed = options.seed * 2 + fold;
  return Forest::Train(x, y, classes, forest);
}

// The forests of both folds, trained in parallel. A fold without points
// (tiny data) borrows the other fold's forest.
absl::StatusOr<std::array<Forest, 2>> TrainForests(const std::vector<TrainingCloud>& clouds,
                                                   int classes, const Options& options) {
  std::array<absl::StatusOr<Forest>, 2> trained = {absl::UnknownError(""), absl::UnknownError("")};
  std::thread other([&] { trained[1] = TrainFoldForest(clouds, classes, 1, options); });
  trained[0] = TrainFoldForest(clouds, classes, 0, options);
  other.join();
  for (int f = 0; f < 2; ++f) {
    if (!trained[f].ok() && !absl::IsNotFound(trained[f].status())) return trained[f].status();
  }
  if (!trained[0].ok() && !trained[1].ok()) {
    return absl::InvalidArgumentError("no labeled training point");
  }
  if (!trained[0].ok()) trained[0] = trained[1];
  if (!trained[1].ok()) trained[1] = trained[0];
  return std::array<Forest, 2>{*std::move(trained[0]), *std::move(trained[1])};
}

// Each point's votes come from the forest of the other fold.
void OutOfFoldVotes(const std::array<Forest, 2>& forests, TrainingCloud* cloud) {
  cloud->votes.resize(cloud->features.rows(), forests[0].num_classes());
  for (uint8_t fold = 0; fold < 2; ++fold) {
    std::vector<Eigen::Index> rows;
    for (size_t i = 0; i < cloud->fold.size(); ++i) {
      if (cloud->fold[i] == fold) rows.push_back(static_cast<Eigen::Index>(i));
    }
    if (rows.empty()) continue;
    const Eigen::MatrixXf votes =
        forests[1 - fold].Probabilities(cloud->features(rows, Eigen::all));
    cloud->votes(rows, Eigen::all) = votes;
  }
}

struct Standardization {
  Eigen::VectorXf mean, scale;
};

Standardization Fit(const std::vector<TrainingCloud>& clouds, Eigen::Index dim) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(dim), square = Eigen::VectorXd::Zero(dim);
  double count = 0;
  for (const TrainingCloud& c : clouds) {
    if (c.features.rows() == 0) continue;
    const Eigen::MatrixXd f = c.features.cast<double>();
    sum += f.colwise().sum().transpose();
    square += f.array().square().colwise().sum().matrix().transpose();
    count += static_cast<double>(f.rows());
  }
  Standardization s{Eigen::VectorXf::Zero(dim), Eigen::VectorXf::Ones(dim)};
  if (count == 0) return s;
  for (Eigen::Index j = 0; j < dim; ++j) {
    const double mean = sum[j] / count;
    const double var = std::max(0.0, square[j] / count - mean * mean);
    s.mean[j] = static_cast<float>(mean);
    s.scale[j] = var > 1e-12 ? static_cast<float>(1.0 / std::sqrt(var)) : 1.0f;
  }
  return s;
}

// The training network of one cloud: reduced, with node and edge features.
absl::StatusOr<learn::AssociativeExample> Network(const TrainingCloud& cloud,
                                                  const Options& options,
                                                  const Standardization& standardization) {
  absl::StatusOr<Reduction> reduction =
      ReduceKdTree(cloud.points, cloud.labels, options.reduction, options.d_max,
                   static_cast<size_t>(options.max_merge));
  if (!reduction.ok()) return reduction.status();
  const Eigen::MatrixXf raw = GroupMeans(cloud.features, *reduction);
  const Eigen::MatrixXf votes = GroupMeans(cloud.votes, *reduction);
  absl::StatusOr<Neighbourhood> graph = BuildGraph(reduction->points, options.graph);
  if (!graph.ok()) return graph.status();
  learn::AssociativeExample example;
  example.node_features = NodeFeatures(votes, raw, options.raw_node_features, standardization.mean,
                                       standardization.scale);
  example.edge_features = EdgeFeatures(*graph, votes, raw);
  example.edges = std::move(graph->edges);
  example.labels = std::move(reduction->labels);
  return example;
}

void SetLossWeights(int classes, double power, std::vector<learn::AssociativeExample>* examples) {
  std::vector<double> count(classes, 0.0);
  double total = 0;
  for (const auto& example : *examples) {
    for (int32_t y : example.labels) count[y] += 1;
    total += static_cast<double>(example.labels.size());
  }
  std::vector<double> weight(classes, 0.0);
  double mean = 0;
  for (int k = 0; k < classes; ++k) {
    weight[k] = count[k] > 0 ? std::pow(count[k] / total, -power) : 0.0;
    mean += weight[k] * count[k] / total;
  }
  for (auto& example : *examples) {
    example.loss_weight.resize(example.labels.size());
    for (size_t i = 0; i < example.labels.size(); ++i) {
      example.loss_weight[i] = static_cast<float>(weight[example.labels[i]] / mean);
    }
  }
}

// P(y_i = k | neighbours' labels) of the chosen label (amn.h).
std::vector<float> Confidence(const learn::AssociativeEnergy& energy,
                              const std::vector<int32_t>& labels) {
  RowMatrixXf score = -energy.unary;
  for (size_t e = 0; e < energy.edges.size(); ++e) {
    const auto [i, j] = energy.edges[e];
    const auto r = static_cast<Eigen::Index>(e);
    score(i, labels[j]) += energy.reward(r, labels[j]);
    score(j, labels[i]) += energy.reward(r, labels[i]);
  }
  std::vector<float> confidence(labels.size());
  for (Eigen::Index i = 0; i < score.rows(); ++i) {
    auto row = score.row(i);
    const float top = row.maxCoeff();
    const float sum = (row.array() - top).exp().sum();
    confidence[static_cast<size_t>(i)] = std::exp(row[labels[static_cast<size_t>(i)]] - top) / sum;
  }
  return confidence;
}

std::string ReductionName(ReductionMode mode) {
  switch (mode) {
    case ReductionMode::kNone:
      return "none";
    case ReductionMode::kPureSubtrees:
      return "adaptive";
    case ReductionMode::kFixedDepth:
      return "depth";
  }
  return "adaptive";
}

}  // namespace

class ModelBuilder {
 public:
  static Model Build(std::vector<std::string> class_names, const Options& options, Forest forest,
                     Standardization standardization, learn::AssociativeWeights weights,
                     TrainingStats stats) {
    Model model;
    model.class_names_ = std::move(class_names);
    model.features_ = options.features;
    model.graph_ = options.graph;
    model.inference_voxel_ = options.inference_voxel;
    model.max_cycles_ = options.max_cycles;
    model.forest_ = std::move(forest);
    model.raw_node_features_ = options.raw_node_features;
    model.mean_ = std::move(standardization.mean);
    model.scale_ = std::move(standardization.scale);
    model.node_weights_ = std::move(weights.node);
    model.edge_weights_ = std::move(weights.edge);
    model.training_ = stats;
    return model;
  }

  static absl::StatusOr<Labeling> LabelNodes(const Model& model, const cloud::Points& points,
                                             const Eigen::MatrixXf& features,
                                             const CancelToken& cancel) {
    const Eigen::MatrixXf votes = model.forest_.Probabilities(features);
    if (votes.rows() != features.rows()) {
      return absl::InvalidArgumentError(absl::StrCat("features: ", features.cols(),
                                                     " columns, the model expects ",
                                                     model.forest_.feature_dim()));
    }
    absl::StatusOr<Neighbourhood> graph = BuildGraph(points, model.graph_);
    if (!graph.ok()) return graph.status();
    if (cancel.Cancelled()) return absl::CancelledError("labeling cancelled");
    const RowMatrixXf x =
        NodeFeatures(votes, features, model.raw_node_features_, model.mean_, model.scale_);
    const RowMatrixXf edge_x = EdgeFeatures(*graph, votes, features);
    const learn::AssociativeWeights weights{model.node_weights_, model.edge_weights_};
    const learn::AssociativeEnergy energy = weights.Energy(x, graph->edges, edge_x);
    learn::ExpansionOptions expansion;
    expansion.max_cycles = model.max_cycles_;
    absl::StatusOr<learn::ExpansionResult> map =
        learn::MinimizeAssociative(energy, expansion, cancel);
    if (!map.ok()) return map.status();
    Labeling result;
    result.confidence = Confidence(energy, map->labels);
    result.labels = std::move(map->labels);
    return result;
  }
};

absl::Status Options::Validate() const {
  if (absl::Status status = features.Validate(); !status.ok()) return status;
  if (absl::Status status = graph.Validate(); !status.ok()) return status;
  if (absl::Status status = forest.Validate(); !status.ok()) return status;
  if (!(c > 0 && std::isfinite(c))) {
    return absl::InvalidArgumentError(absl::StrCat("c: ", c, " must be finite and > 0"));
  }
  if (!(epsilon > 0 && epsilon < 100)) return OutOfRange("epsilon", epsilon, 0, 100);
  if (max_iterations < 1 || max_iterations > 100000) {
    return OutOfRange("max_iterations", max_iterations, 1, 100000);
  }
  if (!(loss_balance >= 0 && loss_balance <= 1)) {
    return OutOfRange("loss_balance", loss_balance, 0, 1);
  }
  if (d_max < 1 || d_max > 64) return OutOfRange("d_max", d_max, 1, 64);
  if (max_merge < 0 || max_merge > 1000000000) {
    return OutOfRange("max_merge", max_merge, 0, 1e9);
  }
  if (samples_per_class < 10 || samples_per_class > 1000000) {
    return OutOfRange("samples_per_class", samples_per_class, 10, 1e6);
  }
  if (!(fold_tile >= 1 && fold_tile <= 1e4)) return OutOfRange("fold_tile", fold_tile, 1, 1e4);
  if (!(inference_voxel >= 0 && inference_voxel <= 10)) {
    return OutOfRange("inference_voxel", inference_voxel, 0, 10);
  }
  if (max_cycles < 1 || max_cycles > 1000) return OutOfRange("max_cycles", max_cycles, 1, 1000);
  if (threads < 0 || threads > 1024) return OutOfRange("threads", threads, 0, 1024);
  return absl::OkStatus();
}

absl::StatusOr<Options> Options::FromParameters(const std::map<std::string, std::string>& params) {
  Options o;
  for (const auto& [key, raw] : params) {
    const std::string value(absl::StripAsciiWhitespace(raw));
    bool ok = true;
    std::string expected = "a number";
    if (key == "c") {
      ok = absl::SimpleAtod(value, &o.c);
    } else if (key == "epsilon") {
      ok = absl::SimpleAtod(value, &o.epsilon);
    } else if (key == "max_iterations") {
      ok = absl::SimpleAtoi(value, &o.max_iterations);
    } else if (key == "loss_balance") {
      ok = absl::SimpleAtod(value, &o.loss_balance);
    } else if (key == "neighbours") {
      ok = absl::SimpleAtoi(value, &o.graph.neighbours);
    } else if (key == "radius") {
      ok = absl::SimpleAtod(value, &o.graph.radius);
    } else if (key == "reduction") {
      expected = "one of none, adaptive, depth";
      if (value == "none") {
        o.reduction = ReductionMode::kNone;
      } else if (value == "adaptive") {
        o.reduction = ReductionMode::kPureSubtrees;
      } else if (value == "depth") {
        o.reduction = ReductionMode::kFixedDepth;
      } else {
        ok = false;
      }
    } else if (key == "max_merge") {
      ok = absl::SimpleAtoi(value, &o.max_merge);
    } else if (key == "d_max") {
      ok = absl::SimpleAtoi(value, &o.d_max);
    } else if (key == "trees") {
      ok = absl::SimpleAtoi(value, &o.forest.trees);
    } else if (key == "tree_depth") {
      ok = absl::SimpleAtoi(value, &o.forest.max_depth);
    } else if (key == "tree_min_samples") {
      ok = absl::SimpleAtoi(value, &o.forest.min_samples);
    } else if (key == "samples_per_class") {
      ok = absl::SimpleAtoi(value, &o.samples_per_class);
    } else if (key == "fold_tile") {
      ok = absl::SimpleAtod(value, &o.fold_tile);
    } else if (key == "raw_node_features") {
      expected = "a boolean (true/false)";
      ok = absl::SimpleAtob(value, &o.raw_node_features);
    } else if (key == "inference_voxel") {
      ok = absl::SimpleAtod(value, &o.inference_voxel);
    } else if (key == "max_cycles") {
      ok = absl::SimpleAtoi(value, &o.max_cycles);
    } else if (key == "threads") {
      ok = absl::SimpleAtoi(value, &o.threads);
    } else if (key == "seed") {
      ok = absl::SimpleAtoi(value, &o.seed);
    } else if (key == "max_neighbours") {
      ok = absl::SimpleAtoi(value, &o.features.max_neighbours);
    } else if (key == "ground_cell") {
      ok = absl::SimpleAtod(value, &o.features.ground_cell);
    } else if (key == "radii") {
      expected = "a comma-separated list of numbers";
      o.features.radii.clear();
      for (absl::string_view part : absl::StrSplit(value, ',')) {
        double r = 0;
        ok = ok && absl::SimpleAtod(absl::StripAsciiWhitespace(part), &r);
        o.features.radii.push_back(r);
      }
    } else {
      return absl::InvalidArgumentError(absl::StrCat(
          "unknown parameter '", key,
          "' (known: c, epsilon, max_iterations, loss_balance, neighbours, radius, reduction, "
          "max_merge, d_max, trees, tree_depth, tree_min_samples, samples_per_class, fold_tile, "
          "raw_node_features, inference_voxel, max_cycles, threads, seed, radii, "
          "max_neighbours, ground_cell)"));
    }
    if (!ok) {
      return absl::InvalidArgumentError(
          absl::StrCat("parameter '", key, "': '", raw, "' is not ", expected));
    }
  }
  if (absl::Status status = o.Validate(); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("parameter ", status.message()));
  }
  return o;
}

std::map<std::string, std::string> Options::ToParameters() const {
  std::vector<std::string> radii;
  for (double r : features.radii) radii.push_back(FormatDouble(r));
  return {{"c", FormatDouble(c)},
          {"epsilon", FormatDouble(epsilon)},
          {"max_iterations", std::to_string(max_iterations)},
          {"loss_balance", FormatDouble(loss_balance)},
          {"neighbours", std::to_string(graph.neighbours)},
          {"radius", FormatDouble(graph.radius)},
          {"reduction", ReductionName(reduction)},
          {"max_merge", std::to_string(max_merge)},
          {"d_max", std::to_string(d_max)},
          {"trees", std::to_string(forest.trees)},
          {"tree_depth", std::to_string(forest.max_depth)},
          {"tree_min_samples", std::to_string(forest.min_samples)},
          {"samples_per_class", std::to_string(samples_per_class)},
          {"fold_tile", FormatDouble(fold_tile)},
          {"raw_node_features", raw_node_features ? "true" : "false"},
          {"inference_voxel", FormatDouble(inference_voxel)},
          {"max_cycles", std::to_string(max_cycles)},
          {"threads", std::to_string(threads)},
          {"seed", std::to_string(seed)},
          {"radii", absl::StrJoin(radii, ",")},
          {"max_neighbours", std::to_string(features.max_neighbours)},
          {"ground_cell", FormatDouble(features.ground_cell)}};
}

absl::StatusOr<Model> Model::WithInference(double inference_voxel, int max_cycles) const {
  if (!(inference_voxel >= 0 && inference_voxel <= 10)) {
    return OutOfRange("inference_voxel", inference_voxel, 0, 10);
  }
  if (max_cycles < 1 || max_cycles > 1000) return OutOfRange("max_cycles", max_cycles, 1, 1000);
  Model copy = *this;
  copy.inference_voxel_ = inference_voxel;
  copy.max_cycles_ = max_cycles;
  return copy;
}

void Model::ToProto(v1::AmnParams* message) const {
  message->Clear();
  features::ToProto(features_, message->mutable_features());
  message->set_version(kAmnVersion);
  message->set_neighbours(static_cast<uint32_t>(graph_.neighbours));
  message->set_radius(graph_.radius);
  message->set_inference_voxel(inference_voxel_);
  message->set_max_cycles(static_cast<uint32_t>(max_cycles_));
  forest_.ToProto(message->mutable_node_classifier());
  message->set_raw_node_features(raw_node_features_);
  message->mutable_feature_mean()->Add(mean_.data(), mean_.data() + mean_.size());
  message->mutable_feature_scale()->Add(scale_.data(), scale_.data() + scale_.size());
  message->set_node_feature_dim(static_cast<uint32_t>(node_weights_.cols()));
  message->set_edge_feature_dim(static_cast<uint32_t>(edge_weights_.cols()));
  for (Eigen::Index k = 0; k < node_weights_.rows(); ++k) {
    for (Eigen::Index j = 0; j < node_weights_.cols(); ++j) {
      message->add_node_weights(node_weights_(k, j));
    }
    for (Eigen::Index j = 0; j < edge_weights_.cols(); ++j) {
      message->add_edge_weights(edge_weights_(k, j));
    }
  }
  v1::AmnTrainingStats* stats = message->mutable_training();
  stats->set_input_points(training_.input_points);
  stats->set_network_nodes(training_.network_nodes);
  stats->set_network_edges(training_.network_edges);
  stats->set_reduction_ratio(training_.reduction_ratio);
  stats->set_oracle_rounds(static_cast<uint32_t>(training_.oracle_rounds));
  stats->set_objective(training_.objective);
  stats->set_seconds(training_.seconds);
}

absl::StatusOr<Model> Model::FromProto(const v1::AmnParams& message,
                                       const std::vector<std::string>& class_names) {
  if (message.version() != static_cast<uint32_t>(kAmnVersion)) {
    return absl::InvalidArgumentError(
        absl::StrCat("amn.version: ", message.version(), ", this build reads ", kAmnVersion));
  }
  absl::StatusOr<features::FeatureOptions> feature_options =
      features::FromProto(message.features());
  if (!feature_options.ok()) return feature_options.status();
  absl::StatusOr<Forest> forest = Forest::FromProto(message.node_classifier());
  if (!forest.ok()) return forest.status();
  const int dim = features::FeatureDim(*feature_options);
  const int classes = forest->num_classes();
  if (forest->feature_dim() != dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        "amn.node_classifier: feature_dim ", forest->feature_dim(), ", the features give ", dim));
  }
  if (classes < 2) return absl::InvalidArgumentError("amn: fewer than two classes");
  if (!class_names.empty() && static_cast<int>(class_names.size()) != classes) {
    return absl::InvalidArgumentError(
        absl::StrCat("amn: ", classes, " classes but ", class_names.size(), " class names"));
  }
  const int node_dim = 1 + classes + (message.raw_node_features() ? dim : 0);
  if (message.node_feature_dim() != static_cast<uint32_t>(node_dim) ||
      message.edge_feature_dim() != static_cast<uint32_t>(kEdgeFeatures)) {
    return absl::InvalidArgumentError(
        absl::StrCat("amn.node_feature_dim/edge_feature_dim: ", message.node_feature_dim(), "/",
                     message.edge_feature_dim(), ", layout ", kAmnVersion, " gives ", node_dim, "/",
                     kEdgeFeatures));
  }
  if (message.node_weights_size() != classes * node_dim ||
      message.edge_weights_size() != classes * kEdgeFeatures) {
    return absl::InvalidArgumentError(
        absl::StrCat("amn.node_weights/edge_weights: ", message.node_weights_size(), "/",
                     message.edge_weights_size(), " values, expected ", classes * node_dim, "/",
                     classes * kEdgeFeatures));
  }
  if (message.feature_mean_size() != dim || message.feature_scale_size() != dim) {
    return absl::InvalidArgumentError(
        absl::StrCat("amn.feature_mean/feature_scale: expected ", dim, " values each"));
  }
  const auto finite = [](const auto& values) {
    return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
  };
  if (!finite(message.node_weights()) || !finite(message.edge_weights()) ||
      !finite(message.feature_mean()) || !finite(message.feature_scale())) {
    return absl::InvalidArgumentError("amn: non-finite weight, mean or scale");
  }
  if (std::any_of(message.edge_weights().begin(), message.edge_weights().end(),
                  [](float v) { return v < 0; })) {
    return absl::InvalidArgumentError("amn.edge_weights: negative (must be associative, >= 0)");
  }
  Options options;
  options.features = *feature_options;
  options.graph.neighbours = static_cast<int>(std::min<uint32_t>(message.neighbours(), 1000));
  options.graph.radius = message.radius();
  options.inference_voxel = message.inference_voxel();
  options.max_cycles = static_cast<int>(std::min<uint32_t>(message.max_cycles(), 100000));
  options.raw_node_features = message.raw_node_features();
  if (absl::Status status = options.graph.Validate(); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("amn.", status.message()));
  }
  if (!(options.inference_voxel >= 0 && options.inference_voxel <= 10) || options.max_cycles < 1 ||
      options.max_cycles > 1000) {
    return absl::InvalidArgumentError("amn: inference_voxel or max_cycles out of range");
  }
  std::vector<std::string> names = class_names;
  for (int k = static_cast<int>(names.size()); k < classes; ++k) names.push_back(std::to_string(k));
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  learn::AssociativeWeights weights;
  weights.node = Eigen::Map<const RowMajor>(message.node_weights().data(), classes, node_dim);
  weights.edge = Eigen::Map<const RowMajor>(message.edge_weights().data(), classes, kEdgeFeatures);
  Standardization standardization{
      Eigen::Map<const Eigen::VectorXf>(message.feature_mean().data(), dim),
      Eigen::Map<const Eigen::VectorXf>(message.feature_scale().data(), dim)};
  TrainingStats stats;
  const v1::AmnTrainingStats& t = message.training();
  stats.input_points = t.input_points();
  stats.network_nodes = t.network_nodes();
  stats.network_edges = t.network_edges();
  stats.reduction_ratio = t.reduction_ratio();
  stats.oracle_rounds = static_cast<int>(t.oracle_rounds());
  stats.objective = t.objective();
  stats.seconds = t.seconds();
  return ModelBuilder::Build(std::move(names), options, *std::move(forest),
                             std::move(standardization), std::move(weights), stats);
}

absl::StatusOr<Model> Train(const std::vector<cloud::LabeledCloud>& data,
                            const std::vector<std::string>& class_names, const Options& options,
                            const JobContext& job) {
  const auto start = Clock::now();
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  const int classes = static_cast<int>(class_names.size());
  if (classes < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("class_names: ", classes, " classes (an AMN needs at least 2)"));
  }
  std::vector<TrainingCloud> clouds;
  TrainingStats stats;
  for (size_t c = 0; c < data.size(); ++c) {
    if (job.cancel.Cancelled()) return absl::CancelledError("training cancelled");
    job.Report("features",
               kFeatureStage * static_cast<double>(c) / static_cast<double>(data.size()),
               absl::StrCat("features of cloud ", c + 1, " of ", data.size()));
    const std::string source = data[c].source.empty() ? absl::StrCat("cloud #", c) : data[c].source;
    absl::StatusOr<TrainingCloud> prepared = Prepare(data[c], source, classes, options, job.cancel);
    if (!prepared.ok()) return prepared.status();
    stats.input_points += prepared->labels.size();
    if (!prepared->labels.empty()) clouds.push_back(*std::move(prepared));
  }
  if (clouds.empty()) return absl::InvalidArgumentError("no labeled training point");

  job.Report("node classifier", kFeatureStage, "cross-fitted forests");
  absl::StatusOr<std::array<Forest, 2>> forests = TrainForests(clouds, classes, options);
  if (!forests.ok()) return forests.status();
  for (TrainingCloud& cloud : clouds) OutOfFoldVotes(*forests, &cloud);
  if (job.cancel.Cancelled()) return absl::CancelledError("training cancelled");

  job.Report("network", kForestStage, "reduction and graphs");
  const Standardization standardization = Fit(clouds, clouds[0].features.cols());
  std::vector<learn::AssociativeExample> examples;
  for (const TrainingCloud& cloud : clouds) {
    absl::StatusOr<learn::AssociativeExample> example = Network(cloud, options, standardization);
    if (!example.ok()) return example.status();
    stats.network_nodes += example->labels.size();
    stats.network_edges += example->edges.size();
    examples.push_back(*std::move(example));
  }
  stats.reduction_ratio =
      static_cast<double>(stats.network_nodes) / static_cast<double>(stats.input_points);
  SetLossWeights(classes, options.loss_balance, &examples);

  learn::MaxMarginOptions learning;
  learning.c = options.c;
  learning.epsilon = options.epsilon;
  learning.max_iterations = options.max_iterations;
  learning.threads = options.threads;
  learning.expansion.max_cycles = options.max_cycles;
  JobContext learning_job{
      job.cancel, [&](std::string_view stage, double fraction, std::string_view message) {
        job.Report(stage, kNetworkStage + (1 - kNetworkStage) * fraction, message);
      }};
  absl::StatusOr<learn::MaxMarginResult> learned =
      learn::LearnMaxMargin(examples, classes, learning, learning_job);
  if (!learned.ok()) return learned.status();
  stats.oracle_rounds = learned->oracle_rounds;
  stats.objective = learned->objective;

  Forest forest = (*forests)[0];
  if (absl::Status status = forest.Append((*forests)[1]); !status.ok()) return status;
  stats.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return ModelBuilder::Build(class_names, options, std::move(forest), standardization,
                             std::move(learned->weights), stats);
}

absl::StatusOr<Labeling> LabelFeatures(const Model& model, const cloud::Points& points,
                                       const Eigen::MatrixXf& features, const CancelToken& cancel) {
  if (features.rows() != static_cast<Eigen::Index>(points.size())) {
    return absl::InvalidArgumentError(
        absl::StrCat("features: ", features.rows(), " rows for ", points.size(), " points"));
  }
  if (model.inference_voxel() <= 0)
    return ModelBuilder::LabelNodes(model, points, features, cancel);
  absl::StatusOr<Reduction> voxels = ReduceVoxels(points, model.inference_voxel());
  if (!voxels.ok()) return voxels.status();
  absl::StatusOr<Labeling> reduced =
      ModelBuilder::LabelNodes(model, voxels->points, GroupMeans(features, *voxels), cancel);
  if (!reduced.ok()) return reduced.status();
  Labeling result;
  result.labels.resize(points.size());
  result.confidence.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    result.labels[i] = reduced->labels[voxels->group_of[i]];
    result.confidence[i] = reduced->confidence[voxels->group_of[i]];
  }
  return result;
}

absl::StatusOr<Labeling> Label(const Model& model, const cloud::PointCloud& cloud,
                               const CancelToken& cancel) {
  if (model.num_classes() == 0) return absl::FailedPreconditionError("amn: empty model");
  absl::StatusOr<cloud::Points> points = cloud::ReadPoints(cloud);
  if (!points.ok()) return points.status();
  const std::vector<uint32_t> finite = cloud::FiniteIndices(*points);
  cloud::Points kept;
  kept.reserve(finite.size());
  for (uint32_t i : finite) kept.push_back((*points)[i]);
  Labeling result;
  result.labels.assign(points->size(), -1);
  result.confidence.assign(points->size(), 0.0f);
  if (kept.empty()) return result;
  absl::StatusOr<Eigen::MatrixXf> features =
      features::ComputeFeatures(kept, model.feature_options(), cancel);
  if (!features.ok()) return features.status();
  absl::StatusOr<Labeling> labeled = LabelFeatures(model, kept, *features, cancel);
  if (!labeled.ok()) return labeled.status();
  for (size_t r = 0; r < finite.size(); ++r) {
    result.labels[finite[r]] = labeled->labels[r];
    result.confidence[finite[r]] = labeled->confidence[r];
  }
  return result;
}

}  // namespace percept::amn
