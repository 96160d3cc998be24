#include "core/pointwise/pointwise.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace percept::pointwise {
namespace {

using ::testing::HasSubstr;

const std::vector<std::string> kClasses = {"ground", "wall", "pole"};

// A street-like scene with three separable classes: a ground plane, a
// vertical wall floating 0.5 m above it and a thin pole.
cloud::LabeledCloud Scene(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0, 1);
  cloud::Points points;
  std::vector<int32_t> labels;
  for (int i = 0; i < 12000; ++i) {
    points.emplace_back(10 * unit(rng), 10 * unit(rng), 0.01f * unit(rng));
    labels.push_back(0);
  }
  for (int i = 0; i < 6000; ++i) {
    points.emplace_back(2.0f, 2 + 6 * unit(rng), 0.5f + 3.5f * unit(rng));
    labels.push_back(1);
  }
  for (int i = 0; i < 800; ++i) {
    const float angle = 2 * static_cast<float>(M_PI) * unit(rng);
    points.emplace_back(7 + 0.1f * std::cos(angle), 7 + 0.1f * std::sin(angle),
                        0.5f + 4.5f * unit(rng));
    labels.push_back(2);
  }
  return {cloud::FromPoints(points), labels, "scene " + std::to_string(seed)};
}

Options FastOptions() {
  Options options;
  options.max_iterations = 100;
  return options;
}

double Accuracy(const Labeling& labeling, const std::vector<int32_t>& truth) {
  size_t correct = 0;
  for (size_t i = 0; i < truth.size(); ++i) correct += labeling.labels[i] == truth[i];
  return static_cast<double>(correct) / static_cast<double>(truth.size());
}

class PointwiseTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto trained = Train({Scene(1)}, kClasses, FastOptions());
    ASSERT_TRUE(trained.ok()) << trained.status();
    model_ = new Model(*std::move(trained));
  }
  static void TearDownTestSuite() { delete model_; }
  static Model* model_;
};
Model* PointwiseTest::model_ = nullptr;

TEST_F(PointwiseTest, LearnsASeparableSceneCompletely) {
  ASSERT_NE(model_, nullptr);
  EXPECT_EQ(model_->class_names(), kClasses);
  const cloud::LabeledCloud test = Scene(2);
  const auto labeling = Label(*model_, test.cloud);
  ASSERT_TRUE(labeling.ok()) << labeling.status();
  EXPECT_EQ(Accuracy(*labeling, test.labels), 1.0);
  for (float c : labeling->confidence) {
    EXPECT_GE(c, 1.0f / 3);
    EXPECT_LE(c, 1.0f);
  }
}

TEST_F(PointwiseTest, ProtoRoundTripGivesIdenticalPredictions) {
  ASSERT_NE(model_, nullptr);
  v1::PointwiseParams message;
  model_->ToProto(&message);
  v1::PointwiseParams parsed;
  ASSERT_TRUE(parsed.ParseFromString(message.SerializeAsString()));
  const auto restored = Model::FromProto(parsed, kClasses);
  ASSERT_TRUE(restored.ok()) << restored.status();
  EXPECT_EQ(restored->class_names(), kClasses);

  const cloud::LabeledCloud test = Scene(3);
  const auto a = Label(*model_, test.cloud);
  const auto b = Label(*restored, test.cloud);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->labels, b->labels);
  EXPECT_EQ(a->confidence, b->confidence);

  const auto unnamed = Model::FromProto(parsed);
  ASSERT_TRUE(unnamed.ok()) << unnamed.status();
  EXPECT_THAT(unnamed->class_names(), ::testing::ElementsAre("0", "1", "2"));
}

TEST_F(PointwiseTest, CorruptProtoIsRejected) {
  ASSERT_NE(model_, nullptr);
  v1::PointwiseParams good;
  model_->ToProto(&good);
  const auto expect_rejected = [](const v1::PointwiseParams& message, const std::string& what,
                                  const std::vector<std::string>& names = kClasses) {
    const auto model = Model::FromProto(message, names);
    EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument) << what;
    EXPECT_THAT(model.status().message(), HasSubstr(what));
  };
  v1::PointwiseParams m = good;
  m.mutable_weights()->RemoveLast();
  expect_rejected(m, "weights");
  m = good;
  m.set_feature_dim(good.feature_dim() + 1);
  expect_rejected(m, "feature_dim");
  m = good;
  m.mutable_feature_mean()->RemoveLast();
  expect_rejected(m, "feature_mean");
  m = good;
  m.mutable_feature_scale()->Add(1.0f);
  expect_rejected(m, "feature_scale");
  m = good;
  m.set_weights(0, NAN);
  expect_rejected(m, "non-finite");
  m = good;
  m.mutable_features()->set_version(99);
  expect_rejected(m, "version");
  m = good;
  m.mutable_features()->clear_radii();
  expect_rejected(m, "radii");
  m = good;
  m.clear_weights();
  expect_rejected(m, "weights");
  expect_rejected(good, "class names", {"only", "two"});
  expect_rejected(v1::PointwiseParams(), "version");

  // Arbitrary bytes never crash the parser or FromProto.
  std::mt19937 rng(5);
  const std::string bytes = good.SerializeAsString();
  for (int trial = 0; trial < 200; ++trial) {
    std::string corrupt = bytes;
    for (int flips = 0; flips < 4; ++flips)
      corrupt[rng() % corrupt.size()] = static_cast<char>(rng());
    corrupt.resize(rng() % (corrupt.size() + 1));
    v1::PointwiseParams message;
    if (!message.ParseFromString(corrupt)) continue;
    const auto model = Model::FromProto(message, kClasses);
    if (model.ok()) {
      EXPECT_EQ(model->num_classes(), 3);
    }
  }
}

TEST_F(PointwiseTest, NonFinitePointsGetNoLabel) {
  ASSERT_NE(model_, nullptr);
  cloud::Points points = {{5, 5, 0}, {NAN, 0, 0}, {5.1f, 5, 0}, {0, INFINITY, 0}};
  const auto labeling = Label(*model_, cloud::FromPoints(points));
  ASSERT_TRUE(labeling.ok()) << labeling.status();
  ASSERT_EQ(labeling->labels.size(), 4u);
  EXPECT_EQ(labeling->labels[1], -1);
  EXPECT_EQ(labeling->confidence[1], 0.0f);
  EXPECT_EQ(labeling->labels[3], -1);
  EXPECT_GE(labeling->labels[0], 0);
  EXPECT_GT(labeling->confidence[2], 0.0f);

  const auto empty = Label(*model_, cloud::FromPoints({}));
  ASSERT_TRUE(empty.ok()) << empty.status();
  EXPECT_TRUE(empty->labels.empty());
}

TEST_F(PointwiseTest, LabelStopsWhenCancelled) {
  ASSERT_NE(model_, nullptr);
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_EQ(Label(*model_, Scene(4).cloud, cancel).status().code(), absl::StatusCode::kCancelled);
}

TEST(PointwiseTrainTest, LearnsSeparableFeatureClusters) {
  const Options options = FastOptions();
  const int dim = features::FeatureDim(options.features);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0, 0.2f);
  Eigen::MatrixXf features(3000, dim);
  std::vector<int32_t> labels(3000);
  for (int i = 0; i < 3000; ++i) {
    labels[i] = i % 3;
    for (int j = 0; j < dim; ++j) features(i, j) = noise(rng) + (j % 3 == labels[i] ? 2.0f : 0.0f);
  }
  labels[7] = -1;  // ignored
  const auto model = TrainOnFeatures(features, labels, kClasses, options);
  ASSERT_TRUE(model.ok()) << model.status();
  const Eigen::MatrixXf p = model->Probabilities(features);
  ASSERT_EQ(p.rows(), 3000);
  ASSERT_EQ(p.cols(), 3);
  for (int i = 0; i < 3000; ++i) {
    if (labels[i] < 0) continue;
    Eigen::Index best = 0;
    p.row(i).maxCoeff(&best);
    EXPECT_EQ(best, labels[i]) << i;
    EXPECT_NEAR(p.row(i).sum(), 1.0f, 1e-5);
  }
  EXPECT_EQ(model->Probabilities(Eigen::MatrixXf(2, dim + 1)).size(), 0);
}

TEST(PointwiseTrainTest, ReportsProgressInOrder) {
  std::vector<std::string> stages;
  std::vector<double> fractions;
  JobContext job;
  job.progress = [&](std::string_view stage, double fraction, std::string_view) {
    stages.emplace_back(stage);
    fractions.push_back(fraction);
  };
  ASSERT_TRUE(Train({Scene(1)}, kClasses, FastOptions(), job).ok());
  ASSERT_GE(stages.size(), 3u);
  EXPECT_EQ(stages.front(), "features");
  EXPECT_EQ(stages.back(), "optimizing");
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  for (size_t i = 1; i < fractions.size(); ++i) EXPECT_GE(fractions[i], fractions[i - 1]);
  EXPECT_GE(fractions.front(), 0.0);
}

TEST(PointwiseTrainTest, CancellationReturnsCancelled) {
  JobContext before;
  before.cancel.Cancel();
  EXPECT_EQ(Train({Scene(1)}, kClasses, FastOptions(), before).status().code(),
            absl::StatusCode::kCancelled);

  JobContext during;
  int iterations = 0;
  during.progress = [&](std::string_view stage, double, std::string_view) {
    if (stage == "optimizing" && ++iterations == 3) during.cancel.Cancel();
  };
  EXPECT_EQ(Train({Scene(1)}, kClasses, FastOptions(), during).status().code(),
            absl::StatusCode::kCancelled);
  EXPECT_EQ(iterations, 3);
}

TEST(PointwiseTrainTest, BadTrainingDataIsRejected) {
  cloud::LabeledCloud data = Scene(1);
  data.labels[10] = 3;
  auto result = Train({data}, kClasses, FastOptions());
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(result.status().message(), HasSubstr("scene 1: label 3 of point 10"));

  data = Scene(1);
  data.labels.pop_back();
  EXPECT_THAT(Train({data}, kClasses, FastOptions()).status().message(), HasSubstr("labels for"));

  data = Scene(1);
  std::fill(data.labels.begin(), data.labels.end(), -1);
  EXPECT_THAT(Train({data}, kClasses, FastOptions()).status().message(),
              HasSubstr("no labeled training points"));
  EXPECT_THAT(Train({Scene(1)}, {}, FastOptions()).status().message(), HasSubstr("class_names"));
}

TEST(OptionsTest, FromParametersParsesEveryKey) {
  const auto options = Options::FromParameters({{"l2", "0.01"},
                                                {"max_iterations", "50"},
                                                {"class_balanced", "false"},
                                                {"balance_power", "0.25"},
                                                {"max_training_points", "1000"},
                                                {"seed", "42"},
                                                {"radii", "0.2, 0.8"},
                                                {"max_neighbours", "16"},
                                                {"ground_cell", "1.5"}});
  ASSERT_TRUE(options.ok()) << options.status();
  EXPECT_EQ(options->l2, 0.01);
  EXPECT_EQ(options->max_iterations, 50);
  EXPECT_FALSE(options->class_balanced);
  EXPECT_EQ(options->balance_power, 0.25);
  EXPECT_EQ(options->max_training_points, 1000);
  EXPECT_EQ(options->seed, 42u);
  EXPECT_EQ(options->features.radii, (std::vector<double>{0.2, 0.8}));
  EXPECT_EQ(options->features.max_neighbours, 16);
  EXPECT_EQ(options->features.ground_cell, 1.5);

  const auto again = Options::FromParameters(options->ToParameters());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->ToParameters(), options->ToParameters());
  EXPECT_TRUE(Options::FromParameters({}).ok());
}

TEST(OptionsTest, FromParametersNamesTheBadKey) {
  const std::vector<std::pair<std::map<std::string, std::string>, std::string>> cases = {
      {{{"learning_rate", "1"}}, "unknown parameter 'learning_rate'"},
      {{{"l2", "abc"}}, "'l2'"},
      {{{"l2", "-1"}}, "l2"},
      {{{"max_iterations", "0"}}, "max_iterations"},
      {{{"max_iterations", "2.5"}}, "'max_iterations'"},
      {{{"class_balanced", "maybe"}}, "'class_balanced'"},
      {{{"balance_power", "2"}}, "balance_power"},
      {{{"max_training_points", "5"}}, "max_training_points"},
      {{{"seed", "-3"}}, "'seed'"},
      {{{"radii", "0.5,,1"}}, "'radii'"},
      {{{"radii", "0.5,100"}}, "radii[1]"},
      {{{"max_neighbours", "1"}}, "max_neighbours"},
      {{{"ground_cell", "nan"}}, "ground_cell"},
  };
  for (const auto& [params, expected] : cases) {
    const auto options = Options::FromParameters(params);
    EXPECT_EQ(options.status().code(), absl::StatusCode::kInvalidArgument) << expected;
    EXPECT_THAT(options.status().message(), HasSubstr(expected));
  }
}

}  // namespace
}  // namespace percept::pointwise
