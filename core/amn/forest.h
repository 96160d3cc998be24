// The AMN's per-point node classifier: a random forest whose class votes
// become node features (the outputs of a non-linear per-point classifier,
// in the spirit of functional max-margin Markov networks; amn issue).
//
// Training is OpenCV's ml::RTrees (Breiman's random forest: bootstrap
// samples, a random subset of sqrt(D) features per split, Gini splits).
// The trained trees are then flattened into plain arrays (the
// DecisionForest message) and evaluated here, on all hardware threads:
// that keeps the stored model small and independent of OpenCV's file
// format, and labels 100 k points in a few tens of milliseconds.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "percept/v1/model.pb.h"

namespace percept::amn {

struct ForestOptions {
  int trees = 24;           // Trees, in [1, 1000].
  int max_depth = 20;       // Depth of a tree at most, in [1, 64].
  int min_samples = 4;      // A node with fewer training samples is a leaf, in [1, 10^6].
  int active_features = 0;  // Features tried per split; 0: sqrt(feature count).
  uint64_t seed = 1;        // Of the bootstrap samples and feature subsets.

  absl::Status Validate() const;  // Names the first bad field.
};

class Forest {
 public:
  Forest() = default;

  // Trains on rows of `features` (N x D) with labels in [0, num_classes).
  // Deterministic for given data, options and seed. INVALID_ARGUMENT for bad options, shapes
  // or labels; INTERNAL when OpenCV fails.
  static absl::StatusOr<Forest> Train(const Eigen::MatrixXf& features,
                                      const std::vector<int32_t>& labels, int num_classes,
                                      const ForestOptions& options);

  int num_classes() const { return classes_; }
  int feature_dim() const { return dim_; }
  int num_trees() const { return static_cast<int>(roots_.size()); }
  size_t num_nodes() const { return feature_.size(); }

  // Adds the trees of `other` (same classes and dimension), e.g. the
  // forests of two training folds into one.
  absl::Status Append(const Forest& other);

  // Votes per class / number of trees, for each row (N x K; rows sum to 1).
  // Empty when the column count is not feature_dim().
  Eigen::MatrixXf Probabilities(const Eigen::MatrixXf& features) const;

  void ToProto(v1::DecisionForest* message) const;
  // Checks every index (children inside the arrays and below a tree's
  // root count, features < feature_dim, leaf classes < class_count) so that
  // a corrupt message cannot make evaluation read out of bounds or loop.
  static absl::StatusOr<Forest> FromProto(const v1::DecisionForest& message);

 private:
  int Leaf(const float* row, size_t stride, uint32_t root) const;

  int classes_ = 0, dim_ = 0;
  std::vector<uint32_t> roots_;
  std::vector<int32_t> feature_;  // -1 for a leaf.
  std::vector<float> threshold_;
  std::vector<int32_t> left_, right_;  // A leaf's class in left_.
};

}  // namespace percept::amn
