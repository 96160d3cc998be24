// Reads the real datasets of ../shared/data (skipped when absent).
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "tests/core/cloud/test_util.h"

namespace percept::cloud {
namespace {

using ::testing::ElementsAre;

std::vector<std::string> FieldNames(const PointCloud& cloud) {
  std::vector<std::string> names;
  for (const Field& f : cloud.fields) names.push_back(f.name);
  return names;
}

// Data lines and how often each label occurs, counted independently of the reader.
struct OaklandFacts {
  size_t points = 0;
  std::map<int32_t, size_t> labels;
};

OaklandFacts CountOakland(const std::filesystem::path& path) {
  OaklandFacts facts;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    ++facts.points;
    std::istringstream values(line);
    double x, y, z;
    int32_t label = 0;
    values >> x >> y >> z >> label;
    ++facts.labels[label];
  }
  return facts;
}

TEST(SharedDataTest, EveryOaklandFileLoadsWithItsPointsAndLabels) {
  PERCEPT_REQUIRE_SHARED_DATA(dir, "oakland");
  const LabelMap map =
      *LabelMap::Load(std::string(PERCEPT_SOURCE_DIR) + "/data/label_maps/oakland5.txt");
  std::vector<size_t> per_class(map.num_classes(), 0);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".xyz_label_conf") continue;
    ++files;
    const OaklandFacts facts = CountOakland(entry.path());
    const auto cloud = ReadCloud(entry.path().string());
    ASSERT_TRUE(cloud.ok()) << cloud.status();
    EXPECT_EQ(cloud->size(), facts.points) << entry.path();
    EXPECT_GT(cloud->size(), 40000u);
    EXPECT_TRUE(cloud->is_dense);
    EXPECT_THAT(FieldNames(*cloud), ElementsAre("x", "y", "z", "label", "confidence"));
    std::map<int32_t, size_t> labels;
    const std::vector<int32_t> raw = *ReadIntField(*cloud, "label");
    for (int32_t label : raw) ++labels[label];
    EXPECT_EQ(labels, facts.labels) << entry.path();
    const auto labeled = ApplyLabelMap(*cloud, map, entry.path().string());
    ASSERT_TRUE(labeled.ok());
    for (int32_t k : labeled->labels) {
      if (k >= 0) ++per_class[k];
    }
    const std::vector<float> confidence = *ReadFloatField(*cloud, "confidence");
    EXPECT_EQ(confidence.front(), 2.0f);
  }
  EXPECT_EQ(files, 7);
  for (int k = 0; k < map.num_classes(); ++k) {
    EXPECT_GT(per_class[k], 0u) << map.class_names()[k];
  }
}

TEST(SharedDataTest, OaklandFirstPoint) {
  PERCEPT_REQUIRE_SHARED_DATA(dir, "oakland");
  const std::string path = (dir / "oakland_part3_aj.xyz_label_conf").string();
  const auto cloud = ReadOakland(path);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_EQ((*ReadPoints(*cloud))[0], Eigen::Vector3f(118.66f, 328.59f, 7.94f));
  EXPECT_EQ((*ReadIntField(*cloud, "label"))[0], 1110);
}

TEST(SharedDataTest, MosdLearn0IsOrganizedWithLabels) {
  PERCEPT_REQUIRE_SHARED_DATA(dir, "mosd");
  const auto cloud = ReadCloud((dir / "learn0.pcd").string());
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_EQ(cloud->width, 640u);
  EXPECT_EQ(cloud->height, 480u);
  EXPECT_TRUE(cloud->organized());
  EXPECT_THAT(FieldNames(*cloud), ElementsAre("label", "x", "y", "z", "rgba"));
  EXPECT_EQ(cloud->FindField("label")->datatype, DataType::kUint32);
  EXPECT_EQ(cloud->FindField("rgba")->datatype, DataType::kUint32);
  const Points points = *ReadPoints(*cloud);
  const std::vector<int32_t> labels = *ReadIntField(*cloud, "label");
  size_t table = 0;
  size_t objects = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      ASSERT_EQ(labels[i], 0) << "NaN point " << i;
      continue;
    }
    table += labels[i] >= 1 && labels[i] <= 9;
    objects += labels[i] >= 20;
  }
  EXPECT_GT(table, 10000u);
  EXPECT_GT(objects, 1000u);
  EXPECT_LT(FiniteIndices(points).size(), points.size());
}

TEST(SharedDataTest, TabletopPcds) {
  PERCEPT_REQUIRE_SHARED_DATA(dir, "tabletop");
  const auto lms = ReadCloud((dir / "table_scene_lms400_downsampled.pcd").string());
  ASSERT_TRUE(lms.ok()) << lms.status();
  EXPECT_EQ(lms->size(), 41049u);
  EXPECT_FALSE(lms->organized());
  EXPECT_THAT(FieldNames(*lms), ElementsAre("x", "y", "z"));
  EXPECT_EQ((*ReadPoints(*lms))[0], Eigen::Vector3f(-0.12531f, -0.28152999f, -1.9203f));

  const auto mug = ReadCloud((dir / "table_scene_mug_stereo_textured.pcd").string());
  ASSERT_TRUE(mug.ok()) << mug.status();
  EXPECT_EQ(mug->width, 640u);
  EXPECT_EQ(mug->height, 480u);
  EXPECT_TRUE(mug->HasField("rgba") || mug->HasField("rgb"));
}

TEST(SharedDataTest, TdtkScanInMetresWithPose) {
  PERCEPT_REQUIRE_SHARED_DATA(dir, "scans");
  const auto scan = ReadCloud((dir / "scan000.3d").string());
  ASSERT_TRUE(scan.ok()) << scan.status();
  EXPECT_EQ(scan->size(), 81360u);
  const Points points = *ReadPoints(*scan);
  EXPECT_TRUE(points[0].isApprox(Eigen::Vector3f(0.101f, 0.0f, 0.0f)));
  EXPECT_TRUE(points[1].isApprox(Eigen::Vector3f(0.100996f, -0.000662149f, 0.000581712f)));
  float max_range = 0;
  for (const auto& p : points) max_range = std::max(max_range, p.norm());
  EXPECT_LT(max_range, 100.0f);  // Metres: an indoor/campus scan, not centimetres.
  EXPECT_GT(max_range, 2.0f);
  EXPECT_TRUE(scan->sensor_origin.isApprox(Eigen::Isometry3d::Identity()));

  const auto next = Read3dtk((dir / "scan001.3d").string());
  ASSERT_TRUE(next.ok()) << next.status();
  EXPECT_TRUE(next->sensor_origin.translation().isApprox(
      Eigen::Vector3d(-0.0310605, -0.0750803, 1.56917), 1e-9));
  const Eigen::Matrix3d r = next->sensor_origin.linear();
  EXPECT_TRUE((r * r.transpose()).isIdentity(1e-12));
  EXPECT_NEAR(r(0, 2), std::sin(-0.852409 * M_PI / 180), 1e-9);  // Degrees.
}

// The header guard must accept every real PCD, whatever PCL version wrote it.
TEST(SharedDataTest, EverySharedPcdReads) {
  PERCEPT_REQUIRE_SHARED_DATA(dir, "models");
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.parent_path())) {
    if (entry.path().extension() != ".pcd") continue;
    ++files;
    const auto cloud = ReadPcd(entry.path().string());
    ASSERT_TRUE(cloud.ok()) << cloud.status();
    EXPECT_GT(cloud->size(), 0u) << entry.path();
  }
  EXPECT_GE(files, 40);
}

}  // namespace
}  // namespace percept::cloud
