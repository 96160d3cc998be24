// Visual and shape vocabularies (rgbd-mrf paper, sections III-E and IV-C):
// Kohonen's LVQ1 with the optimized learning rate (OLVQ1). Codebook vectors
// carry a class; words are split between the classes in proportion to
// their share of the training vectors (at least one each) and start at
// random training vectors of their class. Each step draws a training vector
// x, moves the nearest codebook vector m_c towards x when the classes
// agree (s = +1) and away otherwise (s = -1): m_c += s a_c (x - m_c), with
// its own rate a_c <- a_c / (1 + s a_c), capped at initial_rate.
// Training uses a random `subsample` share of the vectors (the paper: 30 %).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"

namespace percept::rgbd {

struct VocabularyOptions {
  int words = 200;            // Codebook size (the paper's 200).
  double subsample = 0.3;     // Share of the vectors used for training, (0, 1].
  int steps_per_word = 60;    // OLVQ1 steps = steps_per_word * words.
  double initial_rate = 0.3;  // a_c at the start and its cap.
  uint64_t seed = 1;
  absl::Status Validate() const;
};

struct Vocabulary {
  cv::Mat codebook;                 // CV_32F, words x dim.
  std::vector<int32_t> word_class;  // Class of each codebook vector.
  int words() const { return codebook.rows; }
  int dim() const { return codebook.cols; }
};

// `vectors` CV_32F rows, `classes` one class index >= 0 per row (< classes).
// INVALID_ARGUMENT for bad options, sizes that disagree or no vectors.
absl::StatusOr<Vocabulary> TrainVocabulary(const cv::Mat& vectors,
                                           const std::vector<int32_t>& classes, int num_classes,
                                           const VocabularyOptions& options);

// Index of the nearest codebook vector of every row (Euclidean); empty
// when the dimensions differ.
std::vector<int32_t> Quantize(const Vocabulary& vocabulary, const cv::Mat& vectors);

}  // namespace percept::rgbd
