#include "core/amn/reduction.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "absl/strings/str_cat.h"

namespace percept::amn {
namespace {

class KdReducer {
 public:
  KdReducer(const cloud::Points& points, const std::vector<int32_t>& labels, ReductionMode mode,
            int d_max, size_t max_group)
      : points_(points),
        labels_(labels),
        mode_(mode),
        d_max_(d_max),
        max_group_(max_group == 0 ? points.size() : max_group),
        order_(points.size()) {
    std::iota(order_.begin(), order_.end(), 0u);
    result_.group_of.resize(points.size());
  }

  Reduction Run() && {
    if (!order_.empty()) Split(0, order_.size(), 0);
    return std::move(result_);
  }

 private:
  bool Pure(size_t begin, size_t end) const {
    const int32_t first = labels_[order_[begin]];
    for (size_t i = begin + 1; i < end; ++i) {
      if (labels_[order_[i]] != first) return false;
    }
    return true;
  }

  void Split(size_t begin, size_t end, int depth) {
    const bool mergeable = mode_ == ReductionMode::kPureSubtrees && end - begin <= max_group_;
    if (end - begin == 1 || (mergeable && Pure(begin, end)) ||
        (mode_ == ReductionMode::kFixedDepth && depth >= d_max_)) {
      Emit(begin, end);
      return;
    }
    Eigen::Vector3f low = points_[order_[begin]], high = low;
    for (size_t i = begin + 1; i < end; ++i) {
      low = low.cwiseMin(points_[order_[i]]);
      high = high.cwiseMax(points_[order_[i]]);
    }
    Eigen::Index axis = 0;
    if ((high - low).maxCoeff(&axis) <= 0) {  // All at one position: nothing to split.
      Emit(begin, end);
      return;
    }
    const size_t middle = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + static_cast<std::ptrdiff_t>(begin),
                     order_.begin() + static_cast<std::ptrdiff_t>(middle),
                     order_.begin() + static_cast<std::ptrdiff_t>(end),
                     [&](uint32_t a, uint32_t b) { return points_[a][axis] < points_[b][axis]; });
    Split(begin, middle, depth + 1);
    Split(middle, end, depth + 1);
  }

  void Emit(size_t begin, size_t end) {
    const uint32_t group = static_cast<uint32_t>(result_.count.size());
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::unordered_map<int32_t, size_t> votes;
    for (size_t i = begin; i < end; ++i) {
      result_.group_of[order_[i]] = group;
      sum += points_[order_[i]].cast<double>();
      ++votes[labels_[order_[i]]];
    }
    const auto best =
        std::max_element(votes.begin(), votes.end(), [](const auto& a, const auto& b) {
          return a.second < b.second || (a.second == b.second && a.first > b.first);
        });
    result_.count.push_back(static_cast<uint32_t>(end - begin));
    result_.points.push_back((sum / static_cast<double>(end - begin)).cast<float>());
    result_.labels.push_back(best->first);
    result_.impure_points += (end - begin) - best->second;
  }

  const cloud::Points& points_;
  const std::vector<int32_t>& labels_;
  ReductionMode mode_;
  int d_max_;
  size_t max_group_;
  std::vector<uint32_t> order_;
  Reduction result_;
};

}  // namespace

double Reduction::ratio() const {
  return group_of.empty() ? 1.0
                          : static_cast<double>(size()) / static_cast<double>(group_of.size());
}

absl::StatusOr<Reduction> ReduceKdTree(const cloud::Points& points,
                                       const std::vector<int32_t>& labels, ReductionMode mode,
                                       int d_max, size_t max_group) {
  if (labels.size() != points.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("labels: ", labels.size(), " for ", points.size(), " points"));
  }
  if (mode == ReductionMode::kFixedDepth && (d_max < 1 || d_max > 64)) {
    return absl::InvalidArgumentError(absl::StrCat("d_max: ", d_max, " is outside [1, 64]"));
  }
  if (mode == ReductionMode::kNone) {
    Reduction identity;
    identity.group_of.resize(points.size());
    std::iota(identity.group_of.begin(), identity.group_of.end(), 0u);
    identity.count.assign(points.size(), 1);
    identity.points = points;
    identity.labels = labels;
    return identity;
  }
  return KdReducer(points, labels, mode, d_max, max_group).Run();
}

absl::StatusOr<Reduction> ReduceVoxels(const cloud::Points& points, double leaf) {
  if (!(leaf > 0 && std::isfinite(leaf))) {
    return absl::InvalidArgumentError(absl::StrCat("voxel leaf: ", leaf, " must be > 0"));
  }
  Reduction result;
  result.group_of.resize(points.size());
  std::unordered_map<uint64_t, uint32_t> index;
  index.reserve(points.size());
  std::vector<Eigen::Vector3d> sums;
  const double inverse = 1.0 / leaf;
  for (size_t i = 0; i < points.size(); ++i) {
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const auto cell = static_cast<int64_t>(std::floor(points[i][a] * inverse));
      key = (key << 21) | (static_cast<uint64_t>(cell) & 0x1FFFFF);
    }
    const auto [it, inserted] = index.try_emplace(key, static_cast<uint32_t>(sums.size()));
    if (inserted) {
      sums.emplace_back(Eigen::Vector3d::Zero());
      result.count.push_back(0);
    }
    result.group_of[i] = it->second;
    sums[it->second] += points[i].cast<double>();
    ++result.count[it->second];
  }
  result.points.reserve(sums.size());
  for (size_t g = 0; g < sums.size(); ++g) {
    result.points.push_back((sums[g] / static_cast<double>(result.count[g])).cast<float>());
  }
  return result;
}

Eigen::MatrixXf GroupMeans(const Eigen::MatrixXf& values, const Reduction& reduction) {
  Eigen::MatrixXf means =
      Eigen::MatrixXf::Zero(static_cast<Eigen::Index>(reduction.size()), values.cols());
  for (size_t i = 0; i < reduction.group_of.size(); ++i) {
    means.row(reduction.group_of[i]) += values.row(static_cast<Eigen::Index>(i));
  }
  for (size_t g = 0; g < reduction.size(); ++g) {
    means.row(static_cast<Eigen::Index>(g)) /= static_cast<float>(reduction.count[g]);
  }
  return means;
}

}  // namespace percept::amn
