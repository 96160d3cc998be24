#include "core/rgbd/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/strings/str_cat.h"

namespace percept::rgbd {
namespace {

int Nearest(const cv::Mat& codebook, const float* x) {
  int best = 0;
  float best_d = std::numeric_limits<float>::max();
  for (int w = 0; w < codebook.rows; ++w) {
    const float* m = codebook.ptr<float>(w);
    float d = 0;
    for (int k = 0; k < codebook.cols; ++k) {
      const float e = x[k] - m[k];
      d += e * e;
    }
    if (d < best_d) best_d = d, best = w;
  }
  return best;
}

}  // namespace

absl::Status VocabularyOptions::Validate() const {
  if (words < 1) return absl::InvalidArgumentError("words: must be >= 1");
  if (!(subsample > 0 && subsample <= 1)) {
    return absl::InvalidArgumentError("subsample: must be in (0, 1]");
  }
  if (steps_per_word < 1) return absl::InvalidArgumentError("steps_per_word: must be >= 1");
  if (!(initial_rate > 0 && initial_rate < 1)) {
    return absl::InvalidArgumentError("initial_rate: must be in (0, 1)");
  }
  return absl::OkStatus();
}

absl::StatusOr<Vocabulary> TrainVocabulary(const cv::Mat& vectors,
                                           const std::vector<int32_t>& classes, int num_classes,
                                           const VocabularyOptions& o) {
  if (auto st = o.Validate(); !st.ok()) return st;
  if (vectors.type() != CV_32F || vectors.rows == 0) {
    return absl::InvalidArgumentError("vocabulary: no training vectors (CV_32F rows)");
  }
  if (static_cast<size_t>(vectors.rows) != classes.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("vocabulary: ", vectors.rows, " vectors but ", classes.size(), " classes"));
  }
  for (int32_t c : classes) {
    if (c < 0 || c >= num_classes) {
      return absl::InvalidArgumentError(absl::StrCat("vocabulary: class ", c, " out of range"));
    }
  }
  std::mt19937_64 rng(o.seed);
  std::vector<int> sample(classes.size());
  std::iota(sample.begin(), sample.end(), 0);
  std::shuffle(sample.begin(), sample.end(), rng);
  sample.resize(std::max<size_t>(1, static_cast<size_t>(std::ceil(o.subsample * sample.size()))));

  // Words per class in proportion to the class's share (at least one each present).
  std::vector<std::vector<int>> by_class(num_classes);
  for (int i : sample) by_class[classes[i]].push_back(i);
  int present = 0;
  for (const auto& b : by_class) present += b.empty() ? 0 : 1;
  const int words = std::max(o.words, present);
  std::vector<int> quota(num_classes, 0);
  int assigned = 0;
  for (int c = 0; c < num_classes; ++c) {
    if (by_class[c].empty()) continue;
    quota[c] = std::max(1, static_cast<int>(std::floor(static_cast<double>(words) *
                                                       by_class[c].size() / sample.size())));
    assigned += quota[c];
  }
  for (int c = 0; assigned < words; c = (c + 1) % num_classes) {
    if (!by_class[c].empty()) ++quota[c], ++assigned;
  }
  while (assigned > words) {  // Rounding up by the minimum of one: trim the largest.
    const int c = static_cast<int>(std::max_element(quota.begin(), quota.end()) - quota.begin());
    --quota[c], --assigned;
  }
  Vocabulary v;
  v.codebook.create(words, vectors.cols, CV_32F);
  int w = 0;
  for (int c = 0; c < num_classes; ++c) {
    for (int k = 0; k < quota[c]; ++k, ++w) {
      const auto& pool = by_class[c];
      vectors.row(pool[std::uniform_int_distribution<size_t>(0, pool.size() - 1)(rng)])
          .copyTo(v.codebook.row(w));
      v.word_class.push_back(c);
    }
  }
  // OLVQ1.
  std::vector<double> rate(words, o.initial_rate);
  std::uniform_int_distribution<size_t> pick(0, sample.size() - 1);
  const int steps = o.steps_per_word * words;
  for (int t = 0; t < steps; ++t) {
    const int i = sample[pick(rng)];
    const float* x = vectors.ptr<float>(i);
    const int c = Nearest(v.codebook, x);
    const double s = v.word_class[c] == classes[i] ? 1.0 : -1.0;
    float* m = v.codebook.ptr<float>(c);
    const float step = static_cast<float>(s * rate[c]);
    for (int k = 0; k < vectors.cols; ++k) m[k] += step * (x[k] - m[k]);
    rate[c] = std::min(o.initial_rate, rate[c] / (1 + s * rate[c]));
  }
  return v;
}

std::vector<int32_t> Quantize(const Vocabulary& v, const cv::Mat& vectors) {
  std::vector<int32_t> words(vectors.rows, 0);
  if (v.codebook.empty() || vectors.cols != v.codebook.cols) return {};
  if (vectors.rows == 0) return words;
  // |x - m|^2 = |x|^2 - 2 x.m + |m|^2: the nearest word minimizes |m|^2 - 2 x.m,
  // one matrix product for all vectors (near-ties re-checked exactly).
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const cv::Mat x = vectors.isContinuous() ? vectors : vectors.clone();
  const cv::Mat m = v.codebook.isContinuous() ? v.codebook : v.codebook.clone();
  const Eigen::Map<const RowMajor> xs(x.ptr<float>(0), x.rows, x.cols);
  const Eigen::Map<const RowMajor> ms(m.ptr<float>(0), m.rows, m.cols);
  const RowMajor dot = xs * ms.transpose();
  const Eigen::VectorXf norm = ms.rowwise().squaredNorm();
  for (int i = 0; i < vectors.rows; ++i) {
    const float* d = dot.row(i).data();
    int best = 0, second = -1;
    float best_s = std::numeric_limits<float>::max(), second_s = best_s;
    for (int w = 0; w < v.codebook.rows; ++w) {
      const float s = norm[w] - 2 * d[w];
      if (s < best_s) {
        second = best, second_s = best_s, best = w, best_s = s;
      } else if (s < second_s) {
        second = w, second_s = s;
      }
    }
    // Float cancellation can swap two almost equal words: decide those exactly.
    if (second >= 0 && second_s - best_s < 1e-4f * (1 + std::abs(best_s))) {
      best = Nearest(v.codebook, vectors.ptr<float>(i));
    }
    words[i] = best;
  }
  return words;
}

}  // namespace percept::rgbd
