#include "core/amn/forest.h"

#include <random>

#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>

#include <gtest/gtest.h>

namespace percept::amn {
namespace {

// Three classes in 4-D: class = which of x0, x1 is larger, or 2 when both
// are small; x2, x3 are noise.
void Blobs(int rows, uint32_t seed, Eigen::MatrixXf* x, std::vector<int32_t>* y) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0, 1);
  x->resize(rows, 4);
  y->resize(static_cast<size_t>(rows));
  for (int i = 0; i < rows; ++i) {
    for (int d = 0; d < 4; ++d) (*x)(i, d) = unit(rng);
    const float a = (*x)(i, 0), b = (*x)(i, 1);
    (*y)[static_cast<size_t>(i)] = a < 0.3f && b < 0.3f ? 2 : a > b ? 0 : 1;
  }
}

ForestOptions Small() {
  ForestOptions options;
  options.trees = 10;
  options.max_depth = 8;
  options.min_samples = 2;
  return options;
}

TEST(Forest, VotesEqualOpenCvsOwnEvaluation) {
  Eigen::MatrixXf x;
  std::vector<int32_t> y;
  Blobs(600, 1, &x, &y);
  absl::StatusOr<Forest> forest = Forest::Train(x, y, 3, Small());
  ASSERT_TRUE(forest.ok()) << forest.status();
  EXPECT_EQ(forest->num_trees(), 10);

  // The same training run in OpenCV, from the same random state.
  cv::Mat samples(600, 4, CV_32F), responses(600, 1, CV_32S);
  for (int i = 0; i < 600; ++i) {
    responses.at<int>(i) = y[static_cast<size_t>(i)];
    for (int d = 0; d < 4; ++d) samples.at<float>(i, d) = x(i, d);
  }
  cv::Mat var_type(5, 1, CV_8U, cv::Scalar(cv::ml::VAR_ORDERED));
  var_type.at<uchar>(4) = cv::ml::VAR_CATEGORICAL;
  cv::Ptr<cv::ml::RTrees> reference = cv::ml::RTrees::create();
  reference->setMaxDepth(8);
  reference->setMinSampleCount(2);
  reference->setActiveVarCount(0);
  reference->setUseSurrogates(false);
  reference->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, 10, 0));
  cv::theRNG().state = Small().seed;
  ASSERT_TRUE(reference->train(cv::ml::TrainData::create(samples, cv::ml::ROW_SAMPLE, responses,
                                                         cv::noArray(), cv::noArray(),
                                                         cv::noArray(), var_type)));

  Eigen::MatrixXf test;
  std::vector<int32_t> truth;
  Blobs(300, 2, &test, &truth);
  const Eigen::MatrixXf p = forest->Probabilities(test);
  ASSERT_EQ(p.rows(), 300);
  ASSERT_EQ(p.cols(), 3);
  int correct = 0;
  for (int i = 0; i < 300; ++i) {
    cv::Mat row(1, 4, CV_32F), votes;
    for (int d = 0; d < 4; ++d) row.at<float>(0, d) = test(i, d);
    reference->getVotes(row, votes, cv::ml::DTrees::PREDICT_MAX_VOTE);
    for (int k = 0; k < 3; ++k) {
      // Row 0 of getVotes holds the class labels, row 1 the votes.
      const int label = votes.at<int>(0, k);
      EXPECT_NEAR(p(i, label), votes.at<int>(1, k) / 10.0, 1e-6) << "sample " << i;
    }
    EXPECT_NEAR(p.row(i).sum(), 1.0, 1e-5);
    Eigen::Index best = 0;
    p.row(i).maxCoeff(&best);
    correct += best == truth[static_cast<size_t>(i)];
  }
  EXPECT_GE(correct, 270);
}

TEST(Forest, ClassesMissingFromTrainingKeepTheirIndices) {
  // Only classes 1 and 3 of four occur: leaves must still say 1 and 3.
  Eigen::MatrixXf x(40, 1);
  std::vector<int32_t> y(40);
  for (int i = 0; i < 40; ++i) {
    x(i, 0) = static_cast<float>(i);
    y[static_cast<size_t>(i)] = i < 20 ? 1 : 3;
  }
  absl::StatusOr<Forest> forest = Forest::Train(x, y, 4, Small());
  ASSERT_TRUE(forest.ok()) << forest.status();
  Eigen::MatrixXf probe(2, 1);
  probe << 2.0f, 37.0f;
  const Eigen::MatrixXf p = forest->Probabilities(probe);
  EXPECT_GT(p(0, 1), 0.5f);
  EXPECT_GT(p(1, 3), 0.5f);
  EXPECT_FLOAT_EQ(p(0, 0) + p(0, 2), 0.0f);
}

TEST(Forest, ProtoRoundTripAndAppend) {
  Eigen::MatrixXf x;
  std::vector<int32_t> y;
  Blobs(300, 3, &x, &y);
  absl::StatusOr<Forest> forest = Forest::Train(x, y, 3, Small());
  ASSERT_TRUE(forest.ok());
  v1::DecisionForest message;
  forest->ToProto(&message);
  absl::StatusOr<Forest> back = Forest::FromProto(message);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(back->Probabilities(x).isApprox(forest->Probabilities(x)));

  Forest both = *forest;
  ASSERT_TRUE(both.Append(*back).ok());
  EXPECT_EQ(both.num_trees(), 20);
  EXPECT_TRUE(both.Probabilities(x).isApprox(forest->Probabilities(x)));
  EXPECT_TRUE(Forest::Train(x, y, 3, Small())
                  ->Probabilities(x)
                  .isApprox(forest->Probabilities(x)));  // Deterministic.
  Forest other_dim = *Forest::Train(x.leftCols(2), y, 3, Small());
  EXPECT_FALSE(both.Append(other_dim).ok());
  EXPECT_EQ(forest->Probabilities(x.leftCols(2)).size(), 0);
}

TEST(Forest, RejectsCorruptMessages) {
  Eigen::MatrixXf x;
  std::vector<int32_t> y;
  Blobs(200, 4, &x, &y);
  v1::DecisionForest good;
  Forest::Train(x, y, 3, Small())->ToProto(&good);
  int split = 0;
  while (good.feature(split) < 0) ++split;
  int leaf = 0;
  while (good.feature(leaf) >= 0) ++leaf;

  auto rejected = [](const v1::DecisionForest& m) { return !Forest::FromProto(m).ok(); };
  v1::DecisionForest m = good;
  m.set_left(split, split);  // A loop.
  EXPECT_TRUE(rejected(m));
  m = good;
  m.set_right(split, good.feature_size());  // Outside the arrays.
  EXPECT_TRUE(rejected(m));
  m = good;
  m.set_feature(split, 4);  // No such feature.
  EXPECT_TRUE(rejected(m));
  m = good;
  m.set_left(leaf, 3);  // No such class.
  EXPECT_TRUE(rejected(m));
  m = good;
  m.add_roots(static_cast<uint32_t>(good.feature_size()));
  EXPECT_TRUE(rejected(m));
  m = good;
  m.mutable_threshold()->RemoveLast();
  EXPECT_TRUE(rejected(m));
  m = good;
  m.clear_roots();
  EXPECT_TRUE(rejected(m));
}

TEST(Forest, RejectsBadTrainingInput) {
  Eigen::MatrixXf x = Eigen::MatrixXf::Random(10, 2);
  std::vector<int32_t> y(10, 0);
  y[3] = 2;
  EXPECT_EQ(Forest::Train(x, y, 2, Small()).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Forest::Train(x, std::vector<int32_t>(9, 0), 2, Small()).status().code(),
            absl::StatusCode::kInvalidArgument);
  ForestOptions bad = Small();
  bad.trees = 0;
  absl::StatusOr<Forest> result = Forest::Train(x, std::vector<int32_t>(10, 0), 2, bad);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("trees"), std::string::npos);
}

}  // namespace
}  // namespace percept::amn
