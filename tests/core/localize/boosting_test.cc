#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/localize/cascade.h"
#include "core/localize/detect.h"

namespace percept::localize {
namespace {

// An 8 x 8 patch: the top half raised by `top`, the left half by `left`, noise.
cv::Mat Quadrants(bool top, bool left, std::mt19937_64& rng) {
  cv::Mat m(8, 8, CV_8U);
  std::normal_distribution<double> noise(0, 6);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      m.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(80 + (top && y < 4 ? 90 : 0) +
                                                       (left && x < 4 ? 60 : 0) + noise(rng));
  return m;
}

TEST(LocalizeGentleAdaBoostTest, StumpsReachZeroTrainingErrorOnSeparableData) {
  std::mt19937_64 rng(1);
  std::vector<IntegralImages> samples;
  std::vector<int> labels;
  for (int i = 0; i < 60; ++i) {
    const bool positive = i % 2 == 0;
    samples.push_back(IntegralImages::Of(Quadrants(positive, !positive, rng)));
    labels.push_back(positive ? 1 : -1);
  }
  const BoostResult r = Boost(samples, labels, EnumerateFeatures(8, 8, true), 20, 1,
                              SplitCriterion::kSquaredError, 2);
  ASSERT_FALSE(r.training_error.empty());
  EXPECT_EQ(r.training_error.back(), 0.0);
  EXPECT_LE(r.stage.trees.size(), 3u);
}

TEST(LocalizeGentleAdaBoostTest, CartsReachZeroTrainingErrorOnXorData) {
  // Label = top XOR left: no single feature threshold separates it.
  std::mt19937_64 rng(2);
  std::vector<IntegralImages> samples;
  std::vector<int> labels;
  for (int i = 0; i < 80; ++i) {
    const bool top = i % 2, left = (i / 2) % 2;
    samples.push_back(IntegralImages::Of(Quadrants(top, left, rng)));
    labels.push_back(top != left ? 1 : -1);
  }
  for (SplitCriterion c : {SplitCriterion::kSquaredError, SplitCriterion::kMisclassification}) {
    const BoostResult r = Boost(samples, labels, EnumerateFeatures(8, 8, false), 40, 3, c, 2);
    EXPECT_EQ(r.training_error.back(), 0.0) << static_cast<int>(c);
  }
}

// A 12 x 12 positive: a bright disc on a dark ground, with noise.
cv::Mat Disc(std::mt19937_64& rng, int size = 12) {
  cv::Mat m(size, size, CV_8U);
  std::normal_distribution<double> noise(0, 8);
  const double c = (size - 1) / 2.0, r = size * 0.3;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const bool in = (x - c) * (x - c) + (y - c) * (y - c) < r * r;
      m.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>((in ? 200 : 60) + noise(rng));
    }
  return m;
}

cv::Mat Clutter(std::mt19937_64& rng, int w, int h) {
  cv::Mat m(h, w, CV_8U);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>(rng() % 256);
  cv::Mat blurred;
  cv::blur(m, blurred, cv::Size(3, 3));  // Edges and blobs, no discs.
  return blurred;
}

TEST(LocalizeCascadeTrainingTest, LearnsADiscDetectorWithBootstrappedNegatives) {
  std::mt19937_64 rng(3);
  std::vector<cv::Mat> positives;
  for (int i = 0; i < 100; ++i) positives.push_back(Disc(rng));
  std::vector<NegativeImage> negatives;
  for (int i = 0; i < 20; ++i) negatives.push_back({Clutter(rng, 80, 80), {}});
  TrainOptions o;
  o.width = o.height = 12;
  o.max_stages = 4;
  o.features_per_stage = 3000;
  TrainReport report;
  auto cascade = TrainCascade(positives, negatives, o, {}, &report);
  ASSERT_TRUE(cascade.ok()) << cascade.status();
  ASSERT_TRUE(cascade->Validate().ok());
  EXPECT_GE(cascade->stages.size(), 2u);
  EXPECT_EQ(report.stages.size(), cascade->stages.size());
  for (const StageReport& s : report.stages) {
    EXPECT_GE(s.hit_rate, o.min_hit_rate);
    EXPECT_LE(s.false_alarm, o.max_false_alarm);
  }
  // Held-out positives pass, held-out clutter windows mostly do not.
  int hits = 0;
  for (int i = 0; i < 100; ++i) hits += cascade->Detects(IntegralImages::Of(Disc(rng)), 0, 0);
  EXPECT_GE(hits, 95);
  // A disc of twice the size pasted into clutter is found at its place
  // (the centre; with few stages the scale is loose).
  cv::Mat scene = Clutter(rng, 100, 80);
  Disc(rng, 24).copyTo(scene(cv::Rect(50, 30, 24, 24)));
  DetectOptions d;
  d.min_neighbors = 1;
  auto found = Detect(*cascade, scene, d);
  ASSERT_TRUE(found.ok()) << found.status();
  bool at_place = false;
  for (const Detection& det : *found)
    at_place = at_place || cv::norm((det.box.tl() + det.box.br()) / 2 - cv::Point(62, 42)) <= 4;
  std::string boxes;
  for (const Detection& det : *found)
    boxes += std::to_string(det.box.x) + "," + std::to_string(det.box.y) + "," +
             std::to_string(det.box.width) + " ";
  EXPECT_TRUE(at_place) << boxes << " stages " << cascade->stages.size();
  EXPECT_LE(found->size(), 3u);
}

TEST(LocalizeCascadeTrainingTest, RejectsBadInput) {
  std::mt19937_64 rng(4);
  TrainOptions o;
  o.width = o.height = 12;
  std::vector<NegativeImage> negatives = {{Clutter(rng, 40, 40), {}}};
  EXPECT_EQ(TrainCascade({Disc(rng)}, negatives, o, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(TrainCascade({Disc(rng), Disc(rng, 10)}, negatives, o, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(TrainCascade({Disc(rng), Disc(rng)}, {}, o, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  o.min_hit_rate = 1.5;
  EXPECT_EQ(TrainCascade({Disc(rng), Disc(rng)}, negatives, o, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LocalizeCascadeTest, ValidateNamesBrokenIndices) {
  Cascade c;
  c.name = "x";
  c.width = c.height = 10;
  c.features.push_back(EnumerateFeatures(10, 10, false).front());
  Stage s;
  Tree t;
  t.nodes.push_back({0, 0.f, 0, -1});
  t.leaves = {-1.f, 1.f};
  s.trees.push_back(t);
  c.stages.push_back(s);
  EXPECT_TRUE(c.Validate().ok());
  c.stages[0].trees[0].nodes[0].feature = 3;
  EXPECT_NE(c.Validate().message().find("feature index 3"), std::string::npos);
  c.stages[0].trees[0].nodes[0] = {0, 0.f, 0, -2};
  EXPECT_NE(c.Validate().message().find("leaf 2"), std::string::npos);
  c.stages[0].trees[0].nodes[0] = {0, 0.f, 0, 0};
  c.features[0].rects[0].w = 30;
  EXPECT_NE(c.Validate().message().find("outside"), std::string::npos);
}

}  // namespace
}  // namespace percept::localize
