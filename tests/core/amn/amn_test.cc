#include "core/amn/amn.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "core/eval/confusion.h"
#include "core/sim/demo_scene.h"

namespace percept::amn {
namespace {

const std::vector<std::string> kClasses = {"wire", "pole", "facade", "ground", "vegetation"};

cloud::LabeledCloud Street(uint64_t seed) {
  sim::DemoSceneOptions scene;
  scene.seed = seed;
  scene.length = 30;
  scene.point_spacing = 0.12;
  auto map = cloud::LabelMap::FromClasses("demo", {{"wire", {1100}},
                                                   {"pole", {1103}},
                                                   {"facade", {1400}},
                                                   {"ground", {1200}},
                                                   {"vegetation", {1300}}});
  EXPECT_TRUE(map.ok());
  auto labeled = cloud::ApplyLabelMap(sim::MakeDemoStreet(scene), *map, "demo street");
  EXPECT_TRUE(labeled.ok()) << labeled.status();
  return *std::move(labeled);
}

Options Fast() {
  Options options;
  options.features.radii = {0.3, 0.8};
  options.forest.trees = 8;
  options.samples_per_class = 1000;
  options.fold_tile = 5;
  options.max_iterations = 100;
  return options;
}

// Trained once for the tests below.
const Model& Trained() {
  static const Model* model = [] {
    auto trained = Train({Street(1), Street(2)}, kClasses, Fast());
    EXPECT_TRUE(trained.ok()) << trained.status();
    return new Model(trained.ok() ? *std::move(trained) : Model());
  }();
  return *model;
}

TEST(AmnTrain, LabelsAnUnseenSceneWithNonNegativeEdgeWeights) {
  const Model& model = Trained();
  ASSERT_EQ(model.num_classes(), 5);
  EXPECT_GE(model.edge_weights().minCoeff(), 0.0f);
  EXPECT_EQ(model.edge_weights().cols(), kEdgeFeatures);
  EXPECT_EQ(model.node_weights().cols(), 1 + 5 + features::FeatureDim(Fast().features));
  const TrainingStats& stats = model.training();
  EXPECT_GT(stats.input_points, 0u);
  EXPECT_LT(stats.reduction_ratio, 0.5);
  EXPECT_EQ(stats.network_nodes,
            static_cast<uint64_t>(
                std::llround(stats.reduction_ratio * static_cast<double>(stats.input_points))));
  EXPECT_GT(stats.oracle_rounds, 0);

  const cloud::LabeledCloud test = Street(3);
  absl::StatusOr<Labeling> labeling = Label(model, test.cloud);
  ASSERT_TRUE(labeling.ok()) << labeling.status();
  ASSERT_EQ(labeling->labels.size(), test.labels.size());
  eval::ConfusionMatrix confusion(kClasses);
  confusion.Add(test.labels, labeling->labels);
  EXPECT_GE(confusion.OverallAccuracy(), 0.95) << confusion.ToTable();
  for (float c : labeling->confidence) {
    EXPECT_GE(c, 0.0f);
    EXPECT_LE(c, 1.0f);
  }
}

// The model, and so every label, is the same whatever the number of
// learning threads (max_margin.h): the networks' oracle results are summed
// in network order, not in the order the threads finish.
TEST(AmnTrain, LabelsDoNotDependOnTheThreadCount) {
  const std::vector<cloud::LabeledCloud> data = {Street(1), Street(2), Street(4)};
  const cloud::LabeledCloud test = Street(3);
  std::vector<Labeling> labelings;
  std::vector<Model> models;
  for (int threads : {1, 2, 3}) {
    Options options = Fast();
    options.threads = threads;
    absl::StatusOr<Model> model = Train(data, kClasses, options);
    ASSERT_TRUE(model.ok()) << model.status();
    absl::StatusOr<Labeling> labeling = Label(*model, test.cloud);
    ASSERT_TRUE(labeling.ok()) << labeling.status();
    models.push_back(*std::move(model));
    labelings.push_back(*std::move(labeling));
  }
  for (size_t t = 1; t < models.size(); ++t) {
    EXPECT_EQ(models[t].node_weights(), models[0].node_weights()) << t + 1 << " threads";
    EXPECT_EQ(models[t].edge_weights(), models[0].edge_weights()) << t + 1 << " threads";
    EXPECT_EQ(labelings[t].labels, labelings[0].labels) << t + 1 << " threads";
    EXPECT_EQ(labelings[t].confidence, labelings[0].confidence) << t + 1 << " threads";
  }
}

TEST(AmnLabel, VoxelReductionCarriesLabelsBackToEveryPoint) {
  const cloud::LabeledCloud test = Street(4);
  absl::StatusOr<Model> coarse = Trained().WithInference(0.3, 5);
  ASSERT_TRUE(coarse.ok());
  absl::StatusOr<Labeling> fine = Label(Trained(), test.cloud);
  absl::StatusOr<Labeling> reduced = Label(*coarse, test.cloud);
  ASSERT_TRUE(fine.ok() && reduced.ok());
  ASSERT_EQ(reduced->labels.size(), test.labels.size());
  size_t agree = 0;
  for (size_t i = 0; i < test.labels.size(); ++i) {
    EXPECT_GE(reduced->labels[i], 0);
    agree += reduced->labels[i] == fine->labels[i];
  }
  EXPECT_GT(static_cast<double>(agree), 0.8 * static_cast<double>(test.labels.size()));
  EXPECT_FALSE(Trained().WithInference(-1, 5).ok());
  EXPECT_FALSE(Trained().WithInference(0, 0).ok());
}

TEST(AmnLabel, NonFinitePointsGetNoLabel) {
  cloud::LabeledCloud test = Street(5);
  const auto nan = std::numeric_limits<float>::quiet_NaN();
  const cloud::Field* x = test.cloud.FindField("x");
  ASSERT_NE(x, nullptr);
  std::memcpy(test.cloud.PointData(7) + x->offset, &nan, sizeof(nan));
  absl::StatusOr<Labeling> labeling = Label(Trained(), test.cloud);
  ASSERT_TRUE(labeling.ok());
  EXPECT_EQ(labeling->labels[7], -1);
  EXPECT_EQ(labeling->confidence[7], 0.0f);
  EXPECT_GE(labeling->labels[8], 0);
}

TEST(AmnProto, RoundTripLabelsTheSame) {
  const Model& model = Trained();
  v1::AmnParams message;
  model.ToProto(&message);
  EXPECT_EQ(message.version(), static_cast<uint32_t>(kAmnVersion));
  absl::StatusOr<Model> back = Model::FromProto(message, kClasses);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->class_names(), kClasses);
  EXPECT_TRUE(back->node_weights().isApprox(model.node_weights()));
  EXPECT_EQ(back->training().network_nodes, model.training().network_nodes);
  const cloud::LabeledCloud test = Street(6);
  absl::StatusOr<Labeling> a = Label(model, test.cloud), b = Label(*back, test.cloud);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->labels, b->labels);
  absl::StatusOr<Model> unnamed = Model::FromProto(message);
  ASSERT_TRUE(unnamed.ok());
  EXPECT_EQ(unnamed->class_names()[4], "4");
}

TEST(AmnProto, RejectsCorruptMessages) {
  v1::AmnParams good;
  Trained().ToProto(&good);
  auto rejected = [](const v1::AmnParams& m, const std::string& what) {
    absl::StatusOr<Model> model = Model::FromProto(m);
    return !model.ok() && model.status().message().find(what) != std::string::npos;
  };
  v1::AmnParams m = good;
  m.set_edge_weights(0, -0.5f);
  EXPECT_TRUE(rejected(m, "edge_weights"));
  m = good;
  m.mutable_node_weights()->RemoveLast();
  EXPECT_TRUE(rejected(m, "node_weights"));
  m = good;
  m.set_node_weights(3, std::numeric_limits<float>::infinity());
  EXPECT_TRUE(rejected(m, "non-finite"));
  m = good;
  m.set_version(kAmnVersion + 1);
  EXPECT_TRUE(rejected(m, "version"));
  m = good;
  m.set_neighbours(0);
  EXPECT_TRUE(rejected(m, "neighbours"));
  m = good;
  m.mutable_node_classifier()->set_feature(0, 10000);
  EXPECT_TRUE(rejected(m, "node_classifier"));
  m = good;
  m.set_raw_node_features(!good.raw_node_features());
  EXPECT_TRUE(rejected(m, "node_feature_dim"));
  EXPECT_FALSE(Model::FromProto(good, {"only", "two"}).ok());
}

TEST(AmnOptions, RejectsBadParametersWithTheirName) {
  struct Case {
    std::string key, value;
  };
  for (const Case& c : std::vector<Case>{{"c", "0"},
                                         {"c", "-1"},
                                         {"neighbours", "0"},
                                         {"neighbours", "65"},
                                         {"epsilon", "0"},
                                         {"loss_balance", "2"},
                                         {"reduction", "voxel"},
                                         {"d_max", "0"},
                                         {"trees", "0"},
                                         {"samples_per_class", "5"},
                                         {"raw_node_features", "maybe"},
                                         {"inference_voxel", "-0.1"},
                                         {"max_cycles", "x"},
                                         {"radii", "0.5,abc"}}) {
    absl::StatusOr<Options> options = Options::FromParameters({{c.key, c.value}});
    ASSERT_EQ(options.status().code(), absl::StatusCode::kInvalidArgument) << c.key;
    EXPECT_NE(options.status().message().find(c.key), std::string::npos)
        << c.key << ": " << options.status().message();
  }
  absl::StatusOr<Options> unknown = Options::FromParameters({{"k", "8"}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("unknown parameter 'k'"), std::string::npos);

  Options direct;
  direct.c = 0;
  EXPECT_NE(direct.Validate().message().find("c: 0"), std::string::npos);
  direct = Options();
  direct.graph.neighbours = 0;
  EXPECT_NE(direct.Validate().message().find("neighbours: 0"), std::string::npos);
  EXPECT_EQ(Train({Street(1)}, kClasses, direct).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(AmnOptions, ParametersRoundTrip) {
  absl::StatusOr<Options> parsed = Options::FromParameters({{"c", "2.5"},
                                                            {"neighbours", "6"},
                                                            {"reduction", "depth"},
                                                            {"d_max", "10"},
                                                            {"raw_node_features", "false"},
                                                            {"radii", "0.25, 1"},
                                                            {"seed", "7"}});
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(parsed->c, 2.5);
  EXPECT_EQ(parsed->graph.neighbours, 6);
  EXPECT_EQ(parsed->reduction, ReductionMode::kFixedDepth);
  EXPECT_FALSE(parsed->raw_node_features);
  EXPECT_EQ(parsed->features.radii, (std::vector<double>{0.25, 1.0}));
  absl::StatusOr<Options> again = Options::FromParameters(parsed->ToParameters());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->ToParameters(), parsed->ToParameters());
  EXPECT_EQ(Options::FromParameters(Options().ToParameters())->ToParameters(),
            Options().ToParameters());
}

TEST(AmnTrain, RejectsBadDataAndStopsWhenCancelled) {
  cloud::LabeledCloud bad = Street(1);
  bad.labels[0] = 9;
  absl::StatusOr<Model> model = Train({bad}, kClasses, Fast());
  ASSERT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(model.status().message().find("label 9"), std::string::npos);
  EXPECT_EQ(Train({Street(1)}, {"one"}, Fast()).status().code(),
            absl::StatusCode::kInvalidArgument);
  cloud::LabeledCloud unlabeled = Street(1);
  std::fill(unlabeled.labels.begin(), unlabeled.labels.end(), -1);
  EXPECT_EQ(Train({unlabeled}, kClasses, Fast()).status().code(),
            absl::StatusCode::kInvalidArgument);

  JobContext job;
  job.cancel.Cancel();
  EXPECT_EQ(Train({Street(1)}, kClasses, Fast(), job).status().code(),
            absl::StatusCode::kCancelled);
  CancelToken cancel;
  cancel.Cancel();
  EXPECT_EQ(Label(Trained(), Street(2).cloud, cancel).status().code(),
            absl::StatusCode::kCancelled);
}

TEST(AmnTrain, CancelledDuringLearning) {
  // Cancel once max-margin learning has started: training stops there.
  JobContext job;
  bool seen = false;
  job.progress = [&](std::string_view stage, double, std::string_view) {
    if (stage == "max-margin" && !seen) {
      seen = true;
      job.cancel.Cancel();
    }
  };
  EXPECT_EQ(Train({Street(1)}, kClasses, Fast(), job).status().code(),
            absl::StatusCode::kCancelled);
  EXPECT_TRUE(seen);
}

TEST(AmnTrain, ReportsStagesInOrder) {
  JobContext job;
  std::vector<std::string> stages;
  double last = 0;
  job.progress = [&](std::string_view stage, double fraction, std::string_view) {
    if (stages.empty() || stages.back() != stage) stages.emplace_back(stage);
    EXPECT_GE(fraction, last - 1e-12);
    EXPECT_LE(fraction, 1.0);
    last = fraction;
  };
  ASSERT_TRUE(Train({Street(1)}, kClasses, Fast(), job).ok());
  EXPECT_EQ(stages,
            (std::vector<std::string>{"features", "node classifier", "network", "max-margin"}));
  EXPECT_EQ(last, 1.0);
}

}  // namespace
}  // namespace percept::amn
