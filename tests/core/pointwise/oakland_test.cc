// Trains the pointwise model on real Oakland scans and scores it on a scan
// it has not seen. Needs $PERCEPT_SHARED_DATA/oakland (skips otherwise).
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/eval/confusion.h"
#include "core/pointwise/pointwise.h"
#include "tests/oakland_data.h"

namespace percept::pointwise {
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

TEST(OaklandTest, GeneralizesToAnUnseenScan) {
  const char* shared = std::getenv("PERCEPT_SHARED_DATA");
  const fs::path dir = fs::path(shared ? shared : "") / "oakland";
  if (!shared || !fs::is_directory(dir)) {
    GTEST_SKIP() << "PERCEPT_SHARED_DATA is unset or has no oakland/; skipping";
  }
  const auto map = cloud::LabelMap::Load(testdata::OaklandLabelMapPath());
  ASSERT_TRUE(map.ok()) << map.status();

  std::vector<cloud::LabeledCloud> train;
  for (const char* part : {"ak", "am", "an", "ap"}) train.push_back(Load(dir, part, *map));
  const cloud::LabeledCloud test = Load(dir, "ao", *map);
  ASSERT_FALSE(test.labels.empty());

  Options options;
  options.max_training_points = 60000;
  const auto model = Train(train, map->class_names(), options);
  ASSERT_TRUE(model.ok()) << model.status();
  const auto labeling = Label(*model, test.cloud);
  ASSERT_TRUE(labeling.ok()) << labeling.status();

  eval::ConfusionMatrix confusion(map->class_names());
  confusion.Add(test.labels, labeling->labels);
  std::cout << confusion.ToTable();
  EXPECT_GE(confusion.OverallAccuracy(), 0.88);
  for (int k = 0; k < confusion.num_classes(); ++k) {
    EXPECT_GT(confusion.Scores(k).recall, 0) << map->class_names()[k];
  }
}

}  // namespace
}  // namespace percept::pointwise
