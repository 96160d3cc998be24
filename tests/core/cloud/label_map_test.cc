#include "core/cloud/label_map.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/core/cloud/test_util.h"

namespace percept::cloud {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::vector<int32_t> Range(int32_t low, int32_t high) {
  std::vector<int32_t> ids;
  for (int32_t id = low; id <= high; ++id) ids.push_back(id);
  return ids;
}

TEST(LabelMapTest, ShippedOakland5MatchesTheDatasetTable) {
  const absl::StatusOr<LabelMap> map =
      LabelMap::Load(std::string(PERCEPT_SOURCE_DIR) + "/data/label_maps/oakland5.txt");
  ASSERT_TRUE(map.ok()) << map.status();
  EXPECT_EQ(map->name(), "oakland5");
  EXPECT_THAT(map->class_names(), ElementsAre("wire", "pole", "facade", "ground", "vegetation"));
  EXPECT_THAT(map->SourceIds(0), ElementsAre(1100, 1101, 1102, 1105));
  EXPECT_THAT(map->SourceIds(1), ElementsAre(1103, 1104, 1106, 1107, 1110, 1116, 1302, 1303));
  EXPECT_EQ(map->SourceIds(2), Range(1400, 1420));
  std::vector<int32_t> ground = Range(1200, 1207);
  ground.push_back(1301);
  EXPECT_EQ(map->SourceIds(3), ground);
  EXPECT_THAT(map->SourceIds(4), ElementsAre(1300, 1304, 1305, 1306));
  EXPECT_EQ(map->ClassOf(1501), -1);  // vehicle
  EXPECT_EQ(map->ClassOf(1001), -1);  // undet
  EXPECT_EQ(map->ClassOf(1111), -1);  // sign
  EXPECT_EQ(map->ClassOf(1410), 2);
}

TEST(LabelMapTest, ParsesCommentsRangesAndBlankLines) {
  const auto map = LabelMap::Parse("# header\n\n a 1 2-4 # tail\r\nb\t-3--1 10\n", "m");
  ASSERT_TRUE(map.ok()) << map.status();
  EXPECT_EQ(map->name(), "m");
  EXPECT_EQ(map->num_classes(), 2);
  EXPECT_THAT(map->SourceIds(0), ElementsAre(1, 2, 3, 4));
  EXPECT_THAT(map->SourceIds(1), ElementsAre(-3, -2, -1, 10));
  EXPECT_EQ(map->ClassOf(-2), 1);
  EXPECT_EQ(map->ClassOf(5), -1);
}

TEST(LabelMapTest, ToTextRoundTrips) {
  const auto map = LabelMap::Parse("wire 1100 1101 1102 1105\nfacade 1400-1420\n", "x");
  ASSERT_TRUE(map.ok());
  EXPECT_EQ(map->ToText(), "# x\nwire 1100-1102 1105\nfacade 1400-1420\n");
  const auto again = LabelMap::Parse(map->ToText(), "x");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->class_names(), map->class_names());
  EXPECT_EQ(again->SourceIds(0), map->SourceIds(0));
  EXPECT_EQ(again->SourceIds(1), map->SourceIds(1));
}

struct BadMap {
  std::string what;
  std::string text;
  std::string message;
};

void PrintTo(const BadMap& param, std::ostream* os) { *os << param.what; }

class LabelMapErrorTest : public ::testing::TestWithParam<BadMap> {};

TEST_P(LabelMapErrorTest, NamesTheLineAndProblem) {
  const auto map = LabelMap::Parse(GetParam().text, "t");
  ASSERT_FALSE(map.ok());
  EXPECT_EQ(map.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(map.status().message(), HasSubstr(GetParam().message));
}

INSTANTIATE_TEST_SUITE_P(
    AllErrors, LabelMapErrorTest,
    ::testing::Values(BadMap{"empty", "", "label map 't': no classes"},
                      BadMap{"only_comments", "# nothing\n\n", "no classes"},
                      BadMap{"duplicate_id", "a 1 2\nb 3 2\n",
                             "line 2: id 2 of class 'b' already belongs to class 'a'"},
                      BadMap{"duplicate_id_in_range", "a 1-5\nb 5-9\n", "line 2: id 5"},
                      BadMap{"duplicate_class", "a 1\na 2\n", "line 2: duplicate class 'a'"},
                      BadMap{"reversed_range", "a 5-1\n", "line 1: bad range '5-1': start > end"},
                      BadMap{"not_a_number", "a 1 x2\n", "line 1: bad id or range 'x2'"},
                      BadMap{"half_range", "a 1-\n", "bad id or range '1-'"},
                      BadMap{"huge_range", "a 0-2000000000\n", "spans more than"},
                      BadMap{"no_ids", "a 1\nlonely\n", "line 2: class 'lonely' has no ids"}),
    [](const auto& info) { return info.param.what; });

TEST(LabelMapTest, LoadNamesTheFile) {
  const auto missing = LabelMap::Load("/nonexistent/map.txt");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("/nonexistent/map.txt"));
}

class LabelMapFileTest : public testing::TempDirTest {};

TEST_F(LabelMapFileTest, LoadErrorsNameThePathAndLine) {
  const std::string path = Path("bad.txt");
  std::ofstream(path) << "a 1\nb 1\n";
  const auto map = LabelMap::Load(path);
  ASSERT_FALSE(map.ok());
  EXPECT_THAT(map.status().message(), HasSubstr(path + " line 2"));
}

TEST(LabelMapTest, FromClassesRejectsDuplicates) {
  const auto dup_id = LabelMap::FromClasses("m", {{"a", {1, 2}}, {"b", {2}}});
  EXPECT_THAT(dup_id.status().message(), HasSubstr("id 2 already belongs to class 'a'"));
  const auto dup_name = LabelMap::FromClasses("m", {{"a", {1}}, {"a", {2}}});
  EXPECT_THAT(dup_name.status().message(), HasSubstr("'a': duplicate name"));
  const auto ok = LabelMap::FromClasses("m", {{"a", {5, 1}}, {"b", {}}});
  ASSERT_TRUE(ok.ok());
  EXPECT_THAT(ok->SourceIds(0), ElementsAre(1, 5));
}

TEST(LabelMapTest, IdentityMakesOneClassPerDistinctId) {
  const LabelMap map = LabelMap::Identity({30, 1, 30, 20});
  EXPECT_THAT(map.class_names(), ElementsAre("1", "20", "30"));
  EXPECT_EQ(map.ClassOf(20), 1);
  EXPECT_EQ(map.ClassOf(2), -1);
}

TEST(ApplyLabelMapTest, MapsRawLabelsAndIgnoresUnknownOnes) {
  const LabelMap map = *LabelMap::Parse("wire 1100\nground 1200-1201\n");
  PointCloud cloud = FromPoints({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}});
  cloud = *WithField(cloud, "label", DataType::kInt32, {1201, 1100, 1501, 1200});
  const auto labeled = ApplyLabelMap(cloud, map, "scan.pcd");
  ASSERT_TRUE(labeled.ok()) << labeled.status();
  EXPECT_THAT(labeled->labels, ElementsAre(1, 0, -1, 1));
  EXPECT_EQ(labeled->source, "scan.pcd");
  EXPECT_EQ(labeled->cloud.size(), 4u);
}

TEST(ApplyLabelMapTest, FailsWithoutALabelField) {
  const auto labeled = ApplyLabelMap(FromPoints({{0, 0, 0}}), LabelMap::Identity({1}), "a.pcd");
  ASSERT_FALSE(labeled.ok());
  EXPECT_THAT(labeled.status().message(), HasSubstr("a.pcd"));
  EXPECT_THAT(labeled.status().message(), HasSubstr("'label'"));
}

}  // namespace
}  // namespace percept::cloud
