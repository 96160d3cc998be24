// The amn model kind: associative Markov network point labeling (amn paper,
// section 2; Triebel, Schmidt, Martinez Mozos and Burgard).
//
// Network. Nodes are the points (or merged points, see reduction.h), edges
// the symmetric k-nearest-neighbour graph (network.h). Potentials are
// log-linear, equations (2) and (3): log phi(x_i, k) = w_n^k . x_i and
// log psi(x_ij, k, l) = [k == l] w_e^k . x_ij with w_e^k >= 0, so MAP
// inference (equation 6) is a min-cut problem (core/learn).
//
// Node features x_i (layout version 1), Dn = 1 + K (+ D):
//   1 (the bias);
//   log(p_i^k + 0.01) for each class k, p_i = the class votes of a random
//   forest on the point's features (forest.h): the output of a non-linear
//   per-point classifier as node features, in the spirit of functional
//   max-margin Markov networks;
//   when raw_node_features, the point features of core/features,
//   standardized (as the pointwise model sees them).
// Edge features x_ij, all in [0, 1], De = 4:
//   1 (the bias: plain Potts smoothing);
//   1 - |v_i - v_j|, v = verticality (1 - |n_z|) at the first feature
//   scale (radii[0]): agreement of the local surface normals' tilt;
//   sum_k sqrt(p_i^k p_j^k), the Bhattacharyya coefficient of the two
//   forest vote distributions (strong where the classifier sees the same
//   kind of surface on both sides);
//   exp(-|q_i - q_j| / s), q the positions and s the mean of the two
//   nodes' spacing (mean distance to their k nearest): a relative
//   distance, so the feature means the same on full-resolution and on
//   reduced clouds.
//
// Learning (Train). Features on every training cloud; the forest is
// cross-fitted: the labeled points are split into two folds by a
// checkerboard of fold_tile x fold_tile metre ground tiles, one forest is
// trained per fold on a class-stratified sample (at most
// samples_per_class points per class), and each point's node features use
// the forest that did not see it. The labeled points of each cloud are
// then reduced (adaptive kd-tree, section 2.2; merged points take the mean
// node features) and form one network per cloud; w is learned by the
// max-margin structural SVM of core/learn/max_margin.h (equations 4-5)
// with the Hamming loss (optionally class-weighted). The model keeps the
// trees of both fold forests.
//
// Labeling (Label). Features, optional voxel reduction (inference_voxel),
// forest votes, the kNN graph, alpha-expansion (exact for two classes),
// then labels are carried back to every point.
//
// Confidence of point i with label y_i: the probability of y_i under the
// model's conditional distribution of node i given the labels of its
// neighbours (from equation 1, exact given the neighbours):
//   P(y_i = k | y_N(i)) = exp(s_ik) / sum_l exp(s_il),
//   s_ik = w_n^k . x_i + sum_{j in N(i)} [y_j == k] w_e^k . x_ij,
// in [0, 1]. The max-margin scale makes one unit of score one unit of
// Hamming loss, so a confidence of 0.5 means the point's own evidence and
// its neighbours leave two labels tied.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/amn/forest.h"
#include "core/amn/network.h"
#include "core/amn/reduction.h"
#include "core/base/job_context.h"
#include "core/cloud/label_map.h"
#include "core/features/point_features.h"
#include "core/learn/alpha_expansion.h"
#include "percept/v1/model.pb.h"

namespace percept::amn {

// Layout version of the node and edge feature vectors (AmnParams.version).
inline constexpr int kAmnVersion = 1;
inline constexpr int kEdgeFeatures = 4;

struct Options {
  features::FeatureOptions features;
  GraphOptions graph;  // k = 8 nearest neighbours, no radius limit.
  // Max-margin learning (equation 5): C > 0 multiplies the mean per-node
  // structured hinge loss; learning stops when the risk is within epsilon
  // of optimal or after max_iterations cutting-plane iterations.
  double c = 1.0;
  double epsilon = 0.001;
  int max_iterations = 300;
  // Weight of a node's Hamming loss: frequency of its class among the
  // training nodes ^ -loss_balance, normalized to mean 1; in [0, 1]
  // (0: the plain Hamming loss of the paper, 1: every class counts alike).
  // The reduction already evens out the classes' node counts.
  double loss_balance = 0;
  // Training-set reduction (section 2.2): the pure-subtree kd-tree by
  // default, merging pure subtrees of at most max_merge points (0: any
  // size, the paper's parameter-free variant). Unlimited merging leaves
  // five Oakland files' 430 k labeled points as 6 k nodes in which wire (1%
  // of the points) has a third as many nodes as ground (70%): a class mix
  // that biases learning toward the rare classes. 256 keeps about 2% of
  // the points, class boundaries at full resolution and a more faithful
  // mix; percept_amn_eval measures both (overall accuracy +0.2 points).
  // d_max is used by kFixedDepth.
  ReductionMode reduction = ReductionMode::kPureSubtrees;
  int max_merge = 256;
  int d_max = 14;
  // Node classifier: the forest of each fold and its training sample.
  ForestOptions forest;
  int samples_per_class = 4000;  // Per fold, in [10, 10^6].
  double fold_tile = 20.0;       // Metres, in [1, 10^4].
  bool raw_node_features = true;
  // Inference: voxel side (metres) of an optional reduction before
  // inference, 0 = none; alpha-expansion cycles at most.
  double inference_voxel = 0;
  int max_cycles = 5;
  int threads = 0;    // Learning threads (no effect on the model); 0: every hardware thread.
  uint64_t seed = 1;  // Of the fold samples and the forests (not forest.seed).

  absl::Status Validate() const;  // Names the first bad field.
  // From TrainRequest.parameters. Keys: c, epsilon, max_iterations,
  // loss_balance, neighbours, radius, reduction (none | adaptive | depth),
  // max_merge, d_max, trees, tree_depth, tree_min_samples, samples_per_class,
  // fold_tile, raw_node_features (true/false), inference_voxel, max_cycles,
  // threads, seed, radii (comma-separated metres), max_neighbours,
  // ground_cell. Missing keys keep their defaults; unknown keys and
  // unparsable or out-of-range values are INVALID_ARGUMENT naming the key.
  static absl::StatusOr<Options> FromParameters(const std::map<std::string, std::string>& params);
  // Every key above; FromParameters(ToParameters()) is the identity.
  std::map<std::string, std::string> ToParameters() const;
};

// What training did; kept in the model (AmnTrainingStats).
struct TrainingStats {
  uint64_t input_points = 0;   // Labeled training points.
  uint64_t network_nodes = 0;  // After reduction.
  uint64_t network_edges = 0;
  double reduction_ratio = 1;  // network_nodes / input_points.
  int oracle_rounds = 0;
  double objective = 0;
  double seconds = 0;  // Wall time of Train.
};

class Model {
 public:
  Model() = default;

  const std::vector<std::string>& class_names() const { return class_names_; }
  int num_classes() const { return static_cast<int>(class_names_.size()); }
  const features::FeatureOptions& feature_options() const { return features_; }
  const GraphOptions& graph_options() const { return graph_; }
  const Eigen::MatrixXf& node_weights() const { return node_weights_; }  // K x Dn
  const Eigen::MatrixXf& edge_weights() const { return edge_weights_; }  // K x De, >= 0
  const Forest& forest() const { return forest_; }
  const TrainingStats& training() const { return training_; }
  double inference_voxel() const { return inference_voxel_; }

  // A copy that labels with other inference settings (voxel side in metres,
  // >= 0; cycles in [1, 1000]); for experiments and benchmarks.
  absl::StatusOr<Model> WithInference(double inference_voxel, int max_cycles) const;

  // AmnParams does not hold the class names (the stored Model keeps them
  // in its label map): pass them to FromProto; with none the classes are
  // "0", "1", ... FromProto checks the version, every size and index and
  // that every value is finite and every edge weight >= 0; it never
  // crashes on a corrupt message.
  void ToProto(v1::AmnParams* message) const;
  static absl::StatusOr<Model> FromProto(const v1::AmnParams& message,
                                         const std::vector<std::string>& class_names = {});

 private:
  friend class ModelBuilder;

  std::vector<std::string> class_names_;
  features::FeatureOptions features_;
  GraphOptions graph_;
  double inference_voxel_ = 0;
  int max_cycles_ = 5;
  Forest forest_;
  bool raw_node_features_ = true;
  Eigen::VectorXf mean_, scale_;  // standardized = (raw - mean) * scale
  Eigen::MatrixXf node_weights_, edge_weights_;
  TrainingStats training_;
};

// Learns from labeled clouds (labels index `class_names`; -1 ignored;
// non-finite points skipped). Reports stages "features" (0 to 0.3),
// "node classifier" (to 0.45), "network" (to 0.5) and "max-margin" (to 1);
// CANCELLED when job.cancel fires; INVALID_ARGUMENT for bad options, fewer
// than two classes, a label outside [-1, classes) or a label count that
// differs from its cloud's size, or no labeled point.
absl::StatusOr<Model> Train(const std::vector<cloud::LabeledCloud>& data,
                            const std::vector<std::string>& class_names, const Options& options,
                            const JobContext& job = {});

struct Labeling {
  std::vector<int32_t> labels;    // Per point; -1 for non-finite points.
  std::vector<float> confidence;  // Per point in [0, 1] (see above); 0 for -1.
};

// Features on the finite points, then MAP labels (equation 6).
absl::StatusOr<Labeling> Label(const Model& model, const cloud::PointCloud& cloud,
                               const CancelToken& cancel = {});

// The same on finite points whose features (rows of ComputeFeatures with
// the model's feature options) are already known: graph, potentials and
// inference only.
absl::StatusOr<Labeling> LabelFeatures(const Model& model, const cloud::Points& points,
                                       const Eigen::MatrixXf& features,
                                       const CancelToken& cancel = {});

}  // namespace percept::amn
