#include "core/cloud/point_cloud.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/core/cloud/test_util.h"

namespace percept::cloud {
namespace {

using testing::AllTypesCloud;
using ::testing::HasSubstr;

TEST(DataTypeTest, SizesAndNamesMatchPointField) {
  EXPECT_EQ(SizeOf(DataType::kInt8), 1u);
  EXPECT_EQ(SizeOf(DataType::kUint16), 2u);
  EXPECT_EQ(SizeOf(DataType::kFloat32), 4u);
  EXPECT_EQ(SizeOf(DataType::kFloat64), 8u);
  EXPECT_EQ(SizeOf(static_cast<DataType>(0)), 0u);
  EXPECT_EQ(SizeOf(static_cast<DataType>(9)), 0u);
  EXPECT_EQ(DataTypeName(DataType::kUint32), "uint32");
  EXPECT_EQ(DataTypeName(static_cast<DataType>(42)), "unknown");
}

TEST(MakeCloudTest, PacksFieldsInOrder) {
  const PointCloud cloud = MakeCloud(
      4, 2, {{"x", DataType::kFloat32}, {"label", DataType::kInt16}, {"w", DataType::kFloat64}});
  EXPECT_EQ(cloud.point_step, 14u);
  EXPECT_EQ(cloud.row_step, 56u);
  EXPECT_EQ(cloud.data.size(), 112u);
  EXPECT_EQ(cloud.FindField("label")->offset, 4u);
  EXPECT_EQ(cloud.FindField("w")->offset, 6u);
  EXPECT_EQ(cloud.size(), 8u);
  EXPECT_TRUE(cloud.organized());
  EXPECT_FALSE(cloud.HasField("y"));
  EXPECT_TRUE(cloud.Validate().ok());
}

TEST(FromPointsTest, RoundTripsThroughReadPoints) {
  const Points points = {{1, 2, 3}, {-4.5f, 0.25f, 1e-7f}, {NAN, 0, 0}};
  const PointCloud cloud = FromPoints(points);
  EXPECT_EQ(cloud.width, 3u);
  EXPECT_EQ(cloud.height, 1u);
  EXPECT_FALSE(cloud.is_dense);
  const absl::StatusOr<Points> read = ReadPoints(cloud);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ((*read)[1], points[1]);
  EXPECT_TRUE(std::isnan((*read)[2].x()));
  EXPECT_EQ(FiniteIndices(*read), (std::vector<uint32_t>{0, 1}));
  EXPECT_TRUE(FromPoints({{1, 2, 3}}).is_dense);
}

TEST(ReadPointsTest, FailsNamingTheMissingCoordinate) {
  const PointCloud cloud = MakeCloud(2, 1, {{"x", DataType::kFloat32}, {"y", DataType::kFloat32}});
  const absl::StatusOr<Points> points = ReadPoints(cloud);
  ASSERT_FALSE(points.ok());
  EXPECT_EQ(points.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(points.status().message(), HasSubstr("'z'"));
}

TEST(ReadPointsTest, ConvertsEveryDatatype) {
  for (DataType type : {DataType::kInt8, DataType::kUint8, DataType::kInt16, DataType::kUint16,
                        DataType::kInt32, DataType::kUint32, DataType::kFloat64}) {
    PointCloud cloud = MakeCloud(2, 1, {{"z", type}, {"y", type}, {"x", type}});
    cloud = *WithField(cloud, "x", type, {1, 100});
    cloud = *WithField(cloud, "y", type, {2, 101});
    cloud = *WithField(cloud, "z", type, {3, 127});
    const absl::StatusOr<Points> points = ReadPoints(cloud);
    ASSERT_TRUE(points.ok()) << DataTypeName(type);
    EXPECT_EQ((*points)[0], Eigen::Vector3f(1, 2, 3)) << DataTypeName(type);
    EXPECT_EQ((*points)[1], Eigen::Vector3f(100, 101, 127)) << DataTypeName(type);
  }
}

TEST(AccessorsTest, OrganizedCloudWithRowPaddingReadsEveryPoint) {
  const PointCloud cloud = AllTypesCloud();
  ASSERT_TRUE(cloud.Validate().ok()) << cloud.Validate();
  ASSERT_GT(cloud.row_step, cloud.width * cloud.point_step);
  const std::vector<int32_t> i16 = *ReadIntField(cloud, "i16");
  const std::vector<int32_t> u8 = *ReadIntField(cloud, "u8");
  const std::vector<float> f64 = *ReadFloatField(cloud, "f64");
  const uint32_t i16_offset = cloud.FindField("i16")->offset;
  const uint32_t f64_offset = cloud.FindField("f64")->offset;
  ASSERT_EQ(i16.size(), 15u);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const double sign = (i % 2 == 0) ? 1.0 : -1.0;
    EXPECT_EQ(i16[i], sign * static_cast<double>(i * 7 + i16_offset)) << i;
    EXPECT_EQ(u8[i], i % 2 == 0 ? static_cast<int32_t>(i * 7 + cloud.FindField("u8")->offset) : 0);
    EXPECT_FLOAT_EQ(f64[i], sign * (0.125 + 1.7 * static_cast<double>(i)) + f64_offset);
  }
  const Points points = *ReadPoints(cloud);
  EXPECT_TRUE(std::isnan(points[4].x()));
  EXPECT_EQ(FiniteIndices(points).size(), 14u);
}

TEST(AccessorsTest, IntFieldFromFloatsRoundsAndRejectsNan) {
  PointCloud cloud = MakeCloud(3, 1, {{"label", DataType::kFloat32}});
  cloud = *WithField(cloud, "label", DataType::kFloat32, {3.0, -2.0, 1400.0});
  EXPECT_EQ(*ReadIntField(cloud, "label"), (std::vector<int32_t>{3, -2, 1400}));
  cloud = *WithField(cloud, "label", DataType::kFloat32, {1.0, NAN, 2.0});
  const auto labels = ReadIntField(cloud, "label");
  ASSERT_FALSE(labels.ok());
  EXPECT_THAT(labels.status().message(), HasSubstr("point 1"));
  EXPECT_THAT(ReadFloatField(cloud, "nope").status().message(), HasSubstr("'nope'"));
}

TEST(AccessorsTest, Uint32KeepsItsBitPattern) {
  PointCloud cloud = MakeCloud(1, 1, {{"rgba", DataType::kUint32}});
  const uint32_t packed = 0xFF102030u;
  std::memcpy(cloud.data.data(), &packed, 4);
  EXPECT_EQ(static_cast<uint32_t>((*ReadIntField(cloud, "rgba"))[0]), packed);
}

TEST(WithFieldTest, AppendsOverwritesAndRetypes) {
  const PointCloud base = FromPoints({{1, 2, 3}, {4, 5, 6}});
  const PointCloud labeled = *WithField(base, "label", DataType::kInt32, {7, -8});
  EXPECT_EQ(labeled.point_step, 16u);
  EXPECT_EQ(*ReadIntField(labeled, "label"), (std::vector<int32_t>{7, -8}));
  EXPECT_EQ((*ReadPoints(labeled))[1], Eigen::Vector3f(4, 5, 6));

  const PointCloud overwritten = *WithField(labeled, "label", DataType::kInt32, {1, 2});
  EXPECT_EQ(overwritten.point_step, 16u);
  EXPECT_EQ(*ReadIntField(overwritten, "label"), (std::vector<int32_t>{1, 2}));

  const PointCloud retyped = *WithField(labeled, "label", DataType::kUint8, {300, -1});
  EXPECT_EQ(retyped.point_step, 13u);
  EXPECT_EQ(retyped.fields.size(), 4u);
  EXPECT_EQ(retyped.FindField("label")->datatype, DataType::kUint8);
  EXPECT_EQ(*ReadIntField(retyped, "label"), (std::vector<int32_t>{255, 0}));  // Saturated.
  EXPECT_EQ((*ReadPoints(retyped))[0], Eigen::Vector3f(1, 2, 3));
}

TEST(WithFieldTest, RejectsWrongValueCount) {
  const auto result = WithField(FromPoints({{1, 2, 3}}), "label", DataType::kInt32, {1, 2});
  ASSERT_FALSE(result.ok());
  EXPECT_THAT(result.status().message(), HasSubstr("2 values for 1 points"));
}

TEST(PackTest, RemovesPaddingAndKeepsValues) {
  const PointCloud padded = AllTypesCloud();
  const PointCloud packed = Pack(padded);
  EXPECT_EQ(packed.row_step, packed.width * packed.point_step);
  EXPECT_LT(packed.data.size(), padded.data.size());
  ASSERT_TRUE(packed.Validate().ok());
  testing::ExpectSameContent(padded, packed);
}

TEST(PackTest, SortsFieldsByOffsetAndDropsHoles) {
  PointCloud cloud;
  cloud.width = 2;
  cloud.fields = {{"b", 8, DataType::kFloat32, 1}, {"a", 0, DataType::kInt16, 1}};
  cloud.point_step = 16;
  cloud.row_step = 32;
  cloud.data.assign(32, 0);
  const float b = 2.5f;
  const int16_t a = -3;
  std::memcpy(cloud.data.data() + 16 + 8, &b, 4);
  std::memcpy(cloud.data.data() + 16, &a, 2);
  const PointCloud packed = Pack(cloud);
  EXPECT_EQ(packed.point_step, 6u);
  EXPECT_EQ(packed.fields[0].name, "a");
  EXPECT_EQ(packed.fields[1].offset, 2u);
  EXPECT_EQ((*ReadFloatField(packed, "b"))[1], 2.5f);
  EXPECT_EQ((*ReadIntField(packed, "a"))[1], -3);
}

// One broken cloud per Validate rule, with the text its message must name.
struct BadLayout {
  std::string what;
  void (*breaks)(PointCloud&);
  std::string message;
};

void PrintTo(const BadLayout& param, std::ostream* os) { *os << param.what; }

class ValidateTest : public ::testing::TestWithParam<BadLayout> {};

TEST_P(ValidateTest, NamesTheOffendingField) {
  PointCloud cloud = MakeCloud(4, 2, {{"x", DataType::kFloat32}, {"y", DataType::kFloat32}});
  ASSERT_TRUE(cloud.Validate().ok());
  GetParam().breaks(cloud);
  const absl::Status status = cloud.Validate();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr(GetParam().message));
}

INSTANTIATE_TEST_SUITE_P(
    AllRules, ValidateTest,
    ::testing::Values(
        BadLayout{"no_fields", [](PointCloud& c) { c.fields.clear(); }, "cloud.fields: empty"},
        BadLayout{"zero_point_step", [](PointCloud& c) { c.point_step = 0; },
                  "cloud.point_step: 0"},
        BadLayout{"field_past_point", [](PointCloud& c) { c.fields[1].offset = 6; },
                  "cloud.point_step: 8 is smaller than field 'y' (offset 6, 4 bytes)"},
        BadLayout{"unknown_type", [](PointCloud& c) { c.fields[0].datatype = DataType{9}; },
                  "cloud.fields[0].datatype: unknown datatype 9"},
        BadLayout{"zero_count", [](PointCloud& c) { c.fields[1].count = 0; },
                  "cloud.fields[1].count: 0"},
        BadLayout{"duplicate", [](PointCloud& c) { c.fields[1].name = "x"; },
                  "cloud.fields[1].name: duplicate field 'x'"},
        BadLayout{"empty_name", [](PointCloud& c) { c.fields[0].name.clear(); },
                  "cloud.fields[0].name: empty"},
        BadLayout{"short_row", [](PointCloud& c) { c.row_step = 31; },
                  "cloud.row_step: 31 is smaller than width * point_step"},
        BadLayout{"short_data", [](PointCloud& c) { c.data.pop_back(); },
                  "cloud.data: 63 bytes, expected height 2 * row_step 32 = 64"},
        BadLayout{"no_data", [](PointCloud& c) { c.data.clear(); }, "cloud.data: missing"},
        BadLayout{"zero_height", [](PointCloud& c) { c.height = 0; }, "cloud.height: 0"},
        BadLayout{"row_overflow", [](PointCloud& c) { c.width = 1u << 30; },
                  "cloud.width: 1073741824 points of point_step 8 overflow"}),
    [](const auto& info) { return info.param.what; });

}  // namespace
}  // namespace percept::cloud
