// The amn kind on real Oakland scans: trains on three part-3 files, labels
// one it has not seen and compares with the pointwise baseline trained on
// the same files. Needs $PERCEPT_SHARED_DATA/oakland (skips otherwise).
// The full evaluation (more files, every class) is percept_amn_eval.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/amn/amn.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/eval/confusion.h"
#include "core/pointwise/pointwise.h"
#include "tests/oakland_data.h"

namespace percept::amn {
namespace {

namespace fs = std::filesystem;

cloud::LabeledCloud Load(const fs::path& dir, const std::string& part, const cloud::LabelMap& map) {
  const std::string path = (dir / ("oakland_part3_" + part + ".xyz_label_conf")).string();
  auto cloud = cloud::ReadOakland(path);
  EXPECT_TRUE(cloud.ok()) << cloud.status();
  if (!cloud.ok()) return {};
  auto labeled = cloud::ApplyLabelMap(*std::move(cloud), map, path);
  EXPECT_TRUE(labeled.ok()) << labeled.status();
  return labeled.ok() ? *std::move(labeled) : cloud::LabeledCloud{};
}

TEST(AmnOaklandTest, BeatsPointwiseOnAnUnseenScan) {
  const char* shared = std::getenv("PERCEPT_SHARED_DATA");
  const fs::path dir = fs::path(shared ? shared : "") / "oakland";
  if (!shared || !fs::is_directory(dir)) {
    GTEST_SKIP() << "PERCEPT_SHARED_DATA is unset or has no oakland/; skipping";
  }
  const auto map = cloud::LabelMap::Load(testdata::OaklandLabelMapPath());
  ASSERT_TRUE(map.ok()) << map.status();
  std::vector<cloud::LabeledCloud> train;
  for (const char* part : {"ak", "am", "an"}) train.push_back(Load(dir, part, *map));
  const cloud::LabeledCloud test = Load(dir, "ao", *map);
  ASSERT_FALSE(test.labels.empty());

  const auto model = Train(train, map->class_names(), Options());
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_GE(model->edge_weights().minCoeff(), 0.0f);
  EXPECT_LT(model->training().reduction_ratio, 0.2);
  const auto labeling = Label(*model, test.cloud);
  ASSERT_TRUE(labeling.ok()) << labeling.status();
  eval::ConfusionMatrix amn(map->class_names());
  amn.Add(test.labels, labeling->labels);
  std::cout << "amn\n" << amn.ToTable();

  pointwise::Options baseline_options;
  baseline_options.max_training_points = 60000;
  const auto baseline = pointwise::Train(train, map->class_names(), baseline_options);
  ASSERT_TRUE(baseline.ok()) << baseline.status();
  const auto baseline_labeling = pointwise::Label(*baseline, test.cloud);
  ASSERT_TRUE(baseline_labeling.ok());
  eval::ConfusionMatrix pointwise(map->class_names());
  pointwise.Add(test.labels, baseline_labeling->labels);
  std::cout << "pointwise\n" << pointwise.ToTable();

  EXPECT_GE(amn.OverallAccuracy(), 0.95);
  EXPECT_GE(amn.MacroF1(), 0.75);
  EXPECT_GT(amn.OverallAccuracy(), pointwise.OverallAccuracy());
  for (int k = 0; k < amn.num_classes(); ++k) {
    EXPECT_GT(amn.Scores(k).recall, 0) << map->class_names()[k];
  }
}

}  // namespace
}  // namespace percept::amn
