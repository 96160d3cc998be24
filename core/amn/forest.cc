#include "core/amn/forest.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>

#include "absl/strings/str_cat.h"

namespace percept::amn {
namespace {

constexpr Eigen::Index kBlockRows = 512;

absl::Status Range(const char* name, int value, int low, int high) {
  if (value < low || value > high) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": ", value, " is outside [", low, ", ", high, "]"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ForestOptions::Validate() const {
  if (absl::Status s = Range("trees", trees, 1, 1000); !s.ok()) return s;
  if (absl::Status s = Range("max_depth", max_depth, 1, 64); !s.ok()) return s;
  if (absl::Status s = Range("min_samples", min_samples, 1, 1000000); !s.ok()) return s;
  return Range("active_features", active_features, 0, 100000);
}

absl::StatusOr<Forest> Forest::Train(const Eigen::MatrixXf& features,
                                     const std::vector<int32_t>& labels, int num_classes,
                                     const ForestOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  const auto rows = static_cast<int>(features.rows()), dim = static_cast<int>(features.cols());
  if (num_classes < 1) return absl::InvalidArgumentError("num_classes: must be >= 1");
  if (rows == 0 || dim == 0) return absl::InvalidArgumentError("features: no samples");
  if (labels.size() != static_cast<size_t>(rows)) {
    return absl::InvalidArgumentError(
        absl::StrCat("labels: ", labels.size(), " for ", rows, " samples"));
  }
  cv::Mat samples(rows, dim, CV_32F), responses(rows, 1, CV_32S);
  for (int i = 0; i < rows; ++i) {
    if (labels[i] < 0 || labels[i] >= num_classes) {
      return absl::InvalidArgumentError(
          absl::StrCat("labels[", i, "] = ", labels[i], " is outside [0, ", num_classes, ")"));
    }
    responses.at<int>(i) = labels[i];
    for (int d = 0; d < dim; ++d) samples.at<float>(i, d) = features(i, d);
  }
  cv::Mat var_type(dim + 1, 1, CV_8U, cv::Scalar(cv::ml::VAR_ORDERED));
  var_type.at<uchar>(dim) = cv::ml::VAR_CATEGORICAL;

  Forest forest;
  forest.classes_ = num_classes;
  forest.dim_ = dim;
  // RTrees draws its bootstraps and feature subsets from the calling
  // thread's cv::theRNG(): seed it for reproducible forests, then restore it.
  struct SeededRng {
    explicit SeededRng(uint64_t seed) : saved(cv::theRNG().state) {
      cv::theRNG().state = seed == 0 ? 1 : seed;
    }
    ~SeededRng() { cv::theRNG().state = saved; }
    uint64_t saved;
  } seeded(options.seed);
  try {
    cv::Ptr<cv::ml::RTrees> trees = cv::ml::RTrees::create();
    trees->setMaxDepth(options.max_depth);
    trees->setMinSampleCount(options.min_samples);
    trees->setActiveVarCount(options.active_features);
    trees->setUseSurrogates(false);
    trees->setCalculateVarImportance(false);
    trees->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, options.trees, 0));
    if (!trees->train(cv::ml::TrainData::create(samples, cv::ml::ROW_SAMPLE, responses,
                                                cv::noArray(), cv::noArray(), cv::noArray(),
                                                var_type))) {
      return absl::InternalError("RTrees training failed");
    }
    // Leaves hold an index into the sorted labels seen in training, which
    // getVotes returns as its first row.
    cv::Mat votes;
    trees->getVotes(samples.row(0), votes, cv::ml::DTrees::PREDICT_MAX_VOTE);
    const std::vector<cv::ml::DTrees::Node>& nodes = trees->getNodes();
    const std::vector<cv::ml::DTrees::Split>& splits = trees->getSplits();
    // Depth-first renumbering: every child gets a larger index than its parent.
    for (int root : trees->getRoots()) {
      forest.roots_.push_back(static_cast<uint32_t>(forest.feature_.size()));
      std::vector<std::pair<int, int32_t>> stack = {{root, -1}};  // (OpenCV node, parent slot)
      while (!stack.empty()) {
        const auto [source, slot] = stack.back();
        stack.pop_back();
        const auto index = static_cast<int32_t>(forest.feature_.size());
        if (slot >= 0) {
          // Encoded as 2 * parent + side.
          (slot % 2 == 0 ? forest.left_ : forest.right_)[slot / 2] = index;
        }
        const cv::ml::DTrees::Node& node = nodes[source];
        if (node.split < 0) {
          forest.feature_.push_back(-1);
          forest.threshold_.push_back(0);
          forest.left_.push_back(votes.at<int>(0, node.classIdx));
          forest.right_.push_back(0);
          continue;
        }
        const cv::ml::DTrees::Split& split = splits[node.split];
        forest.feature_.push_back(split.varIdx);
        forest.threshold_.push_back(split.c);
        forest.left_.push_back(0);
        forest.right_.push_back(0);
        // OpenCV goes left when x <= c, swapped for an inversed split.
        const int low = split.inversed ? node.right : node.left;
        const int high = split.inversed ? node.left : node.right;
        stack.push_back({high, 2 * index + 1});
        stack.push_back({low, 2 * index});
      }
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("RTrees: ", e.what()));
  }
  return forest;
}

absl::Status Forest::Append(const Forest& other) {
  if (other.classes_ != classes_ || other.dim_ != dim_) {
    return absl::InvalidArgumentError("forests differ in classes or feature dimension");
  }
  const auto offset = static_cast<int32_t>(feature_.size());
  for (uint32_t root : other.roots_) roots_.push_back(root + static_cast<uint32_t>(offset));
  for (size_t n = 0; n < other.feature_.size(); ++n) {
    const bool leaf = other.feature_[n] < 0;
    feature_.push_back(other.feature_[n]);
    threshold_.push_back(other.threshold_[n]);
    left_.push_back(leaf ? other.left_[n] : other.left_[n] + offset);
    right_.push_back(leaf ? 0 : other.right_[n] + offset);
  }
  return absl::OkStatus();
}

int Forest::Leaf(const float* row, size_t stride, uint32_t root) const {
  int32_t n = static_cast<int32_t>(root);
  while (feature_[n] >= 0) {
    n = row[static_cast<size_t>(feature_[n]) * stride] <= threshold_[n] ? left_[n] : right_[n];
  }
  return left_[n];
}

Eigen::MatrixXf Forest::Probabilities(const Eigen::MatrixXf& features) const {
  if (features.cols() != dim_ || roots_.empty()) return {};
  const Eigen::Index rows = features.rows();
  Eigen::MatrixXf result = Eigen::MatrixXf::Zero(rows, classes_);
  const Eigen::Index blocks = (rows + kBlockRows - 1) / kBlockRows;
  const Eigen::Index threads =
      std::clamp<Eigen::Index>(static_cast<Eigen::Index>(std::thread::hardware_concurrency()), 1,
                               std::max<Eigen::Index>(1, blocks));
  const float vote = 1.0f / static_cast<float>(roots_.size());
  auto work = [&](Eigen::Index t) {
    using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    RowMajor block;
    for (Eigen::Index b = t; b < blocks; b += threads) {
      const Eigen::Index begin = b * kBlockRows, count = std::min(kBlockRows, rows - begin);
      block = features.middleRows(begin, count);
      for (Eigen::Index i = 0; i < count; ++i) {
        const float* row = block.row(i).data();
        for (uint32_t root : roots_) result(begin + i, Leaf(row, 1, root)) += vote;
      }
    }
  };
  std::vector<std::thread> pool;
  for (Eigen::Index t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (std::thread& thread : pool) thread.join();
  return result;
}

void Forest::ToProto(v1::DecisionForest* message) const {
  message->Clear();
  message->set_class_count(static_cast<uint32_t>(classes_));
  message->set_feature_dim(static_cast<uint32_t>(dim_));
  message->mutable_roots()->Add(roots_.begin(), roots_.end());
  message->mutable_feature()->Add(feature_.begin(), feature_.end());
  message->mutable_threshold()->Add(threshold_.begin(), threshold_.end());
  message->mutable_left()->Add(left_.begin(), left_.end());
  message->mutable_right()->Add(right_.begin(), right_.end());
}

absl::StatusOr<Forest> Forest::FromProto(const v1::DecisionForest& message) {
  const int n = message.feature_size();
  if (message.threshold_size() != n || message.left_size() != n || message.right_size() != n) {
    return absl::InvalidArgumentError("node_classifier: arrays of different lengths");
  }
  if (message.class_count() < 1 || message.class_count() > 10000 || message.feature_dim() < 1 ||
      message.feature_dim() > 100000) {
    return absl::InvalidArgumentError("node_classifier: bad class_count or feature_dim");
  }
  if (message.roots_size() == 0) return absl::InvalidArgumentError("node_classifier: no trees");
  Forest forest;
  forest.classes_ = static_cast<int>(message.class_count());
  forest.dim_ = static_cast<int>(message.feature_dim());
  for (uint32_t root : message.roots()) {
    if (root >= static_cast<uint32_t>(n)) {
      return absl::InvalidArgumentError(absl::StrCat("node_classifier: root ", root, " of ", n));
    }
  }
  for (int i = 0; i < n; ++i) {
    const int32_t f = message.feature(i);
    if (f < 0) {
      if (message.left(i) < 0 || message.left(i) >= forest.classes_) {
        return absl::InvalidArgumentError(
            absl::StrCat("node_classifier: leaf ", i, " has class ", message.left(i)));
      }
      continue;
    }
    // Children after their parent: every walk ends at a leaf.
    if (f >= forest.dim_ || message.left(i) <= i || message.left(i) >= n || message.right(i) <= i ||
        message.right(i) >= n || !std::isfinite(message.threshold(i))) {
      return absl::InvalidArgumentError(absl::StrCat("node_classifier: bad split node ", i));
    }
  }
  forest.roots_.assign(message.roots().begin(), message.roots().end());
  forest.feature_.assign(message.feature().begin(), message.feature().end());
  forest.threshold_.assign(message.threshold().begin(), message.threshold().end());
  forest.left_.assign(message.left().begin(), message.left().end());
  forest.right_.assign(message.right().begin(), message.right().end());
  return forest;
}

}  // namespace percept::amn
