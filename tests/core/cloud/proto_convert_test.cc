#include "core/cloud/proto_convert.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "tests/core/cloud/test_util.h"

namespace percept::cloud {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

v1::PointCloud ValidMessage() {
  PointCloud cloud = MakeCloud(
      3, 2, {{"x", DataType::kFloat32}, {"y", DataType::kFloat32}, {"z", DataType::kFloat64}});
  v1::PointCloud message;
  ToProto(cloud, &message);
  return message;
}

TEST(CloudProtoTest, RoundTripKeepsLayoutValuesAndMetadata) {
  PointCloud cloud = testing::AllTypesCloud();
  cloud.frame_id = "base_link";
  cloud.stamp_ns = 1234567890123;
  cloud.is_dense = false;
  cloud.sensor_origin =
      Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 2).normalized());
  v1::PointCloud message;
  ToProto(cloud, &message);
  EXPECT_EQ(message.fields_size(), 10);
  EXPECT_EQ(message.fields(9).datatype(), v1::PointField::FLOAT64);
  EXPECT_EQ(message.row_step(), cloud.row_step);
  EXPECT_FALSE(message.is_bigendian());
  const absl::StatusOr<PointCloud> back = FromProto(message);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->frame_id, "base_link");
  EXPECT_EQ(back->stamp_ns, 1234567890123);
  EXPECT_EQ(back->height, 3u);
  EXPECT_EQ(back->row_step, cloud.row_step);
  EXPECT_EQ(back->data, cloud.data);
  EXPECT_TRUE(back->sensor_origin.isApprox(cloud.sensor_origin, 1e-12));
  testing::ExpectSameContent(cloud, *back);
}

TEST(CloudProtoTest, CountZeroIsReadAsOne) {
  v1::PointCloud message = ValidMessage();
  message.mutable_fields(0)->set_count(0);
  const absl::StatusOr<PointCloud> cloud = FromProto(message);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_EQ(cloud->fields[0].count, 1u);
}

// fuzz/regressions/cloud_proto/rows_without_points: 2.9e9 rows of width 0
// passed validation and made Pack loop over every empty row.
TEST(CloudProtoTest, RowsWithoutPointsAreRejected) {
  v1::PointCloud message = ValidMessage();
  message.set_width(0);
  message.set_height(2885565434u);
  message.set_row_step(0);
  message.clear_data();
  const absl::StatusOr<PointCloud> cloud = FromProto(message);
  EXPECT_EQ(cloud.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(cloud.status().message(), "cloud.width")) << cloud.status();
}

TEST(CloudProtoTest, EmptyCloudIsValid) {
  v1::PointCloud message = ValidMessage();
  message.set_width(0);
  message.set_height(1);
  message.set_row_step(0);
  message.clear_data();
  const absl::StatusOr<PointCloud> cloud = FromProto(message);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_TRUE(cloud->empty());
}

struct BadMessage {
  std::string what;
  void (*breaks)(v1::PointCloud&);
  std::string message;
};

void PrintTo(const BadMessage& param, std::ostream* os) { *os << param.what; }

class CloudProtoErrorTest : public ::testing::TestWithParam<BadMessage> {};

TEST_P(CloudProtoErrorTest, IsInvalidArgumentNamingTheField) {
  v1::PointCloud message = ValidMessage();
  ASSERT_TRUE(FromProto(message).ok());
  GetParam().breaks(message);
  const absl::StatusOr<PointCloud> cloud = FromProto(message);
  ASSERT_FALSE(cloud.ok());
  EXPECT_EQ(cloud.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(cloud.status().message(), HasSubstr(GetParam().message));
}

INSTANTIATE_TEST_SUITE_P(
    EveryRule, CloudProtoErrorTest,
    ::testing::Values(
        BadMessage{"empty_fields", [](v1::PointCloud& m) { m.clear_fields(); },
                   "cloud.fields: empty"},
        BadMessage{"missing_data", [](v1::PointCloud& m) { m.clear_data(); },
                   "cloud.data: missing (expected 96 bytes"},
        BadMessage{"point_step_zero", [](v1::PointCloud& m) { m.set_point_step(0); },
                   "cloud.point_step: 0"},
        BadMessage{"point_step_smaller_than_field",
                   [](v1::PointCloud& m) {
                     m.set_point_step(12);
                     m.set_row_step(36);
                     m.mutable_data()->resize(72);
                   },
                   "cloud.point_step: 12 is smaller than field 'z' (offset 8, 8 bytes)"},
        BadMessage{"count_past_point_step",
                   [](v1::PointCloud& m) { m.mutable_fields(1)->set_count(4); },
                   "cloud.point_step: 16 is smaller than field 'y' (offset 4, 16 bytes)"},
        BadMessage{"row_step_short", [](v1::PointCloud& m) { m.set_row_step(47); },
                   "cloud.row_step: 47 is smaller than width * point_step (3 * 16 = 48)"},
        BadMessage{"data_truncated", [](v1::PointCloud& m) { m.mutable_data()->pop_back(); },
                   "cloud.data: 95 bytes, expected height 2 * row_step 48 = 96"},
        BadMessage{"data_too_long", [](v1::PointCloud& m) { m.mutable_data()->push_back('x'); },
                   "cloud.data: 97 bytes"},
        BadMessage{"datatype_unspecified",
                   [](v1::PointCloud& m) {
                     m.mutable_fields(2)->set_datatype(v1::PointField::DATATYPE_UNSPECIFIED);
                   },
                   "cloud.fields[2].datatype: unknown datatype 0 of field 'z'"},
        BadMessage{"datatype_out_of_enum",
                   [](v1::PointCloud& m) {
                     m.mutable_fields(1)->set_datatype(static_cast<v1::PointField::DataType>(263));
                   },
                   "cloud.fields[1].datatype: unknown datatype 263"},
        BadMessage{"duplicate_name", [](v1::PointCloud& m) { m.mutable_fields(2)->set_name("x"); },
                   "cloud.fields[2].name: duplicate field 'x'"},
        BadMessage{"empty_name", [](v1::PointCloud& m) { m.mutable_fields(1)->clear_name(); },
                   "cloud.fields[1].name: empty"},
        BadMessage{"height_zero", [](v1::PointCloud& m) { m.set_height(0); }, "cloud.height: 0"},
        BadMessage{"size_overflow",
                   [](v1::PointCloud& m) {
                     m.set_width(0xFFFFFFFFu);
                     m.set_height(0xFFFFFFFFu);
                     m.set_row_step(0xFFFFFFFFu);
                   },
                   "cloud.width: 4294967295 points of point_step 16 overflow"},
        BadMessage{"rows_too_large",
                   [](v1::PointCloud& m) {
                     m.set_height(0xFFFFFFFFu);
                     m.set_row_step(0xFFFFFFFFu);
                   },
                   "expected height 4294967295 * row_step 4294967295 = 18446744065119617025"},
        BadMessage{"big_endian", [](v1::PointCloud& m) { m.set_is_bigendian(true); },
                   "cloud.is_bigendian"},
        BadMessage{
            "origin_nan",
            [](v1::PointCloud& m) { m.mutable_sensor_origin()->mutable_position()->set_x(NAN); },
            "cloud.sensor_origin: not finite"}),
    [](const auto& info) { return info.param.what; });

TEST(CloudProtoTest, MissingCoordinatesPassConversionButNotReadPoints) {
  v1::PointCloud message = ValidMessage();
  message.mutable_fields(1)->set_name("intensity");
  const absl::StatusOr<PointCloud> cloud = FromProto(message);
  ASSERT_TRUE(cloud.ok());
  const auto points = ReadPoints(*cloud);
  ASSERT_FALSE(points.ok());
  EXPECT_THAT(points.status().message(), HasSubstr("'y'"));
}

TEST(PoseProtoTest, RoundTripsAndNormalizes) {
  const Eigen::Isometry3d pose(Eigen::Translation3d(-1, 0.5, 2) *
                               Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()));
  v1::Pose message;
  ToProto(pose, &message);
  EXPECT_TRUE(FromProto(message).isApprox(pose, 1e-12));

  message.mutable_orientation()->set_w(message.orientation().w() * 3);
  message.mutable_orientation()->set_z(message.orientation().z() * 3);
  EXPECT_TRUE(FromProto(message).isApprox(pose, 1e-12));
}

TEST(PoseProtoTest, AllZeroQuaternionIsIdentity) {
  v1::Pose message;
  message.mutable_position()->set_z(4);
  const Eigen::Isometry3d pose = FromProto(message);
  EXPECT_TRUE(pose.linear().isIdentity());
  EXPECT_EQ(pose.translation(), Eigen::Vector3d(0, 0, 4));
}

TEST(LabelMapProtoTest, RoundTrips) {
  const LabelMap map = *LabelMap::Parse("wire 1100 1101\nfacade 1400-1402\n", "five");
  v1::LabelMap message;
  ToProto(map, &message);
  EXPECT_EQ(message.name(), "five");
  ASSERT_EQ(message.classes_size(), 2);
  EXPECT_EQ(message.classes(1).name(), "facade");
  EXPECT_THAT(message.classes(1).source_ids(), ElementsAre(1400, 1401, 1402));
  const absl::StatusOr<LabelMap> back = FromProto(message);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->name(), "five");
  EXPECT_EQ(back->class_names(), map.class_names());
  EXPECT_EQ(back->ClassOf(1401), 1);
}

TEST(LabelMapProtoTest, RejectsDuplicatesNamingTheField) {
  v1::LabelMap message;
  message.add_classes()->set_name("a");
  message.mutable_classes(0)->add_source_ids(7);
  message.add_classes()->set_name("b");
  message.mutable_classes(1)->add_source_ids(7);
  const absl::StatusOr<LabelMap> map = FromProto(message);
  ASSERT_FALSE(map.ok());
  EXPECT_EQ(map.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(map.status().message(),
              HasSubstr("label_map.classes: class 'b': id 7 already belongs to class 'a'"));
  message.mutable_classes(1)->set_name("a");
  message.mutable_classes(1)->set_source_ids(0, 8);
  EXPECT_THAT(FromProto(message).status().message(), HasSubstr("duplicate name"));
}

}  // namespace
}  // namespace percept::cloud
