#include "core/cloud/io.h"

#include <cmath>
#include <cstring>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/core/cloud/test_util.h"

namespace percept::cloud {
namespace {

using ::testing::HasSubstr;

class IoTest : public testing::TempDirTest {
 protected:
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = Path(name);
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
};

struct Encoding {
  std::string name;
  std::string extension;
  absl::Status (*write)(const PointCloud&, const std::string&);
};

class RoundTripTest : public IoTest, public ::testing::WithParamInterface<Encoding> {};

TEST_P(RoundTripTest, PreservesFieldsValuesAndOrganization) {
  PointCloud cloud = testing::AllTypesCloud();
  cloud.is_dense = false;
  const std::string path = Path("cloud" + GetParam().extension);
  ASSERT_TRUE(GetParam().write(cloud, path).ok());
  const absl::StatusOr<PointCloud> back = ReadCloud(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->height, 3u);
  EXPECT_EQ(back->width, 5u);
  EXPECT_TRUE(back->organized());
  EXPECT_FALSE(back->is_dense);
  testing::ExpectSameContent(cloud, *back);
}

TEST_P(RoundTripTest, PreservesUnorganizedFloatClouds) {
  Points points;
  for (int i = 0; i < 1000; ++i) {
    points.emplace_back(std::sin(i) * 1e3f, std::cos(i) / 7.0f, static_cast<float>(i) * 1e-5f);
  }
  const PointCloud cloud = FromPoints(points);
  const std::string path = Path("points" + GetParam().extension);
  ASSERT_TRUE(GetParam().write(cloud, path).ok());
  const absl::StatusOr<PointCloud> back = ReadCloud(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->height, 1u);
  EXPECT_TRUE(back->is_dense);
  EXPECT_EQ(*ReadPoints(*back), points);
}

INSTANTIATE_TEST_SUITE_P(
    AllEncodings, RoundTripTest,
    ::testing::Values(
        Encoding{"pcd_ascii", ".pcd",
                 [](const PointCloud& c, const std::string& p) {
                   return WritePcd(c, p, PcdEncoding::kAscii);
                 }},
        Encoding{"pcd_binary", ".pcd",
                 [](const PointCloud& c, const std::string& p) {
                   return WritePcd(c, p, PcdEncoding::kBinary);
                 }},
        Encoding{"pcd_binary_compressed", ".pcd",
                 [](const PointCloud& c, const std::string& p) { return WriteCloud(c, p); }},
        Encoding{"ply_ascii", ".ply",
                 [](const PointCloud& c, const std::string& p) { return WritePly(c, p, false); }},
        Encoding{"ply_binary", ".ply",
                 [](const PointCloud& c, const std::string& p) { return WriteCloud(c, p); }}),
    [](const auto& info) { return info.param.name; });

TEST_F(IoTest, PcdKeepsTheSensorOrigin) {
  PointCloud cloud = FromPoints({{1, 2, 3}});
  cloud.sensor_origin =
      Eigen::Translation3d(0.5, -1, 2) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY());
  const std::string path = Path("origin.pcd");
  ASSERT_TRUE(WritePcd(cloud, path, PcdEncoding::kBinary).ok());
  const auto back = ReadPcd(path);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(back->sensor_origin.isApprox(cloud.sensor_origin, 1e-6));
}

TEST_F(IoTest, PcdWithMultiElementField) {
  PointCloud grown;
  grown.width = 2;
  grown.fields = {{"x", 0, DataType::kFloat32, 1},
                  {"y", 4, DataType::kFloat32, 1},
                  {"z", 8, DataType::kFloat32, 1},
                  {"hist", 12, DataType::kFloat32, 3}};
  grown.point_step = 24;
  grown.row_step = 48;
  grown.data.resize(48);
  for (size_t i = 0; i < 12; ++i) {
    const float v = static_cast<float>(i) + 0.5f;
    std::memcpy(grown.data.data() + 4 * i, &v, 4);
  }
  for (PcdEncoding encoding :
       {PcdEncoding::kAscii, PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
    const std::string path = Path("hist.pcd");
    ASSERT_TRUE(WritePcd(grown, path, encoding).ok());
    const auto back = ReadPcd(path);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->FindField("hist")->count, 3u);
    EXPECT_EQ(back->data, grown.data);
  }
}

TEST_F(IoTest, EmptyCloudRoundTripsAsPcdAndIsRefusedAsPly) {
  const PointCloud cloud = FromPoints({});
  for (PcdEncoding encoding :
       {PcdEncoding::kAscii, PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
    const std::string path = Path("empty.pcd");
    ASSERT_TRUE(WritePcd(cloud, path, encoding).ok());
    const auto back = ReadPcd(path);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_TRUE(back->empty());
    EXPECT_TRUE(back->HasField("z"));
  }
  const absl::Status ply = WritePly(cloud, Path("empty.ply"));
  EXPECT_EQ(ply.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(ply.message(), HasSubstr("PLY needs points"));
}

TEST_F(IoTest, MissingFilesAreNotFoundNamingThePath) {
  for (const std::string name : {"none.pcd", "none.ply", "none.xyz_label_conf", "none.3d"}) {
    const std::string path = Path(name);
    const auto cloud = ReadCloud(path);
    EXPECT_EQ(cloud.status().code(), absl::StatusCode::kNotFound) << name;
    EXPECT_THAT(cloud.status().message(), HasSubstr(path));
  }
}

// Files that crash PCL's readers or make them allocate what the header
// claims; each must be a plain INVALID_ARGUMENT naming the file.
TEST_F(IoTest, CorruptFilesAreInvalidArgumentNamingThePath) {
  const std::string pcd = "VERSION 0.7\nFIELDS x\nSIZE 4\nTYPE F\nCOUNT 1\n";
  const std::vector<std::pair<std::string, std::string>> files = {
      {"garbage.pcd", "this is not a point cloud\n\x01\x02"},
      {"empty.pcd", ""},
      {"no_fields.pcd", "DATA ascii\n1 2 3\n"},
      {"no_data_line.pcd", pcd + "WIDTH 1\n"},
      // PCL's reader dereferenced null on these (fuzz/regressions/cloud_readers).
      {"unknown_line.pcd", std::string("RE7ON 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\n"
                                       "WIDTH 2\nPOINTS 2\nDATA binary\n") +
                               std::string(16, '\0')},
      // PCL's reader parses a body line starting with a keyword as header
      // (fuzz/regressions/cloud_readers/pcd_body_keyword).
      {"body_keyword.pcd", pcd + "WIDTH 2\nHEIGHT 1\nDATA binary\n\nCOLUMNS x y\n"},
      {"bomb_binary.pcd", pcd + "WIDTH 4000000000\nHEIGHT 1\nDATA binary\n1234"},
      {"bomb_ascii.pcd", pcd + "WIDTH 400000000\nHEIGHT 1\nDATA ascii\n1\n2\n"},
      {"bomb_compressed.pcd",
       pcd + "WIDTH 2\nHEIGHT 1\nDATA binary_compressed\n\x04\0\0\0\xff\xff\xff\x7f" + "abcd"},
      {"short_compressed.pcd", pcd + "WIDTH 2\nHEIGHT 1\nDATA binary_compressed\n\x04\0"},
      {"overflow.pcd", pcd + "WIDTH 18446744073709551615\nHEIGHT 2\nDATA binary\n"},
      {"bad_size.pcd", "FIELDS x y\nSIZE 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n"},
      {"bad_type.pcd", "FIELDS x\nSIZE 3\nTYPE F\nWIDTH 1\nDATA ascii\n1\n"},
      // PCL's reader dereferenced null on a two-byte float (fuzz/regressions).
      {"half_float.pcd", "FIELDS x y\nSIZE 4 2\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n"},
      {"unknown_type.pcd", "FIELDS x\nSIZE 4\nTYPE Q\nWIDTH 1\nDATA ascii\n1\n"},
      {"zero_count.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 0 1\nWIDTH 1\nDATA binary\n1234"},
      {"missing_type.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F\nWIDTH 1\nDATA ascii\n1 2\n"},
      {"garbage.ply", "this is not a point cloud\n"},
      {"bomb.ply",
       "ply\nformat ascii 1.0\nelement vertex 2000000000000\nproperty float x\nend_header\n1\n"},
      {"short.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 200\nproperty float x\n"
       "end_header\n1234"},
      {"no_end.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"},
      {"bad_property.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n1\n"},
  };
  for (const auto& [name, text] : files) {
    const std::string path = Write(name, text);
    const auto cloud = ReadCloud(path);
    ASSERT_FALSE(cloud.ok()) << name;
    EXPECT_EQ(cloud.status().code(), absl::StatusCode::kInvalidArgument) << name;
    EXPECT_THAT(cloud.status().message(), HasSubstr(path)) << name;
  }
}

TEST_F(IoTest, TruncatedBinaryPcdFails) {
  const std::string path = Path("cut.pcd");
  ASSERT_TRUE(WritePcd(FromPoints(Points(100, {1, 2, 3})), path, PcdEncoding::kBinary).ok());
  std::ifstream in(path, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const size_t body = bytes.find("DATA binary\n") + 12;
  ASSERT_GT(bytes.size(), body + 1200);  // PCL pads the file after the points.
  const auto cloud = ReadPcd(Write("cut2.pcd", bytes.substr(0, body + 600)));
  EXPECT_EQ(cloud.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(cloud.status().message(), HasSubstr("cut2.pcd"));
}

TEST_F(IoTest, UnknownExtensionIsRejected) {
  EXPECT_THAT(ReadCloud(Path("a.txt")).status().message(), HasSubstr("unknown cloud format"));
  EXPECT_THAT(WriteCloud(FromPoints({}), Path("a.xyz")).message(), HasSubstr(".pcd or .ply"));
}

TEST_F(IoTest, WritingIntoAMissingDirectoryFails) {
  const absl::Status status = WriteCloud(FromPoints({{1, 2, 3}}), Path("no/such/dir/a.pcd"));
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(status.message(), HasSubstr("no/such/dir"));
}

TEST_F(IoTest, WritingAnInvalidCloudFails) {
  PointCloud cloud = FromPoints({{1, 2, 3}});
  cloud.data.pop_back();
  const absl::Status status = WritePcd(cloud, Path("bad.pcd"));
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("cloud.data"));
}

TEST_F(IoTest, OaklandReadsPointsLabelsAndConfidence) {
  const std::string path = Write("a.xyz_label_conf",
                                 "# header\n#  Total -- 3\n1.5 -2.25 3 1200 2\n"
                                 "\n0.1 0.2 0.3 1400 0.5 \r\n-7e2 8 9 1103 2\n");
  const auto cloud = ReadOakland(path);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  ASSERT_EQ(cloud->size(), 3u);
  EXPECT_TRUE(cloud->is_dense);
  EXPECT_EQ(cloud->FindField("label")->datatype, DataType::kInt32);
  EXPECT_EQ(cloud->FindField("confidence")->datatype, DataType::kFloat32);
  EXPECT_EQ((*ReadPoints(*cloud))[0], Eigen::Vector3f(1.5f, -2.25f, 3.0f));
  EXPECT_EQ((*ReadPoints(*cloud))[2], Eigen::Vector3f(-700.0f, 8.0f, 9.0f));
  EXPECT_EQ(*ReadIntField(*cloud, "label"), (std::vector<int32_t>{1200, 1400, 1103}));
  EXPECT_EQ(*ReadFloatField(*cloud, "confidence"), (std::vector<float>{2.0f, 0.5f, 2.0f}));
}

TEST_F(IoTest, OaklandBadLinesNameFileAndLine) {
  for (const std::string body :
       {"1 2 3 1200\n", "1 2 3 1200 2 9\n", "1 2 x 1200 2\n", "1 2 3 12.5 2\n"}) {
    const std::string path = Write("bad.xyz_label_conf", "# h\n0 0 0 1 2\n" + body);
    const auto cloud = ReadOakland(path);
    ASSERT_FALSE(cloud.ok()) << body;
    EXPECT_EQ(cloud.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(cloud.status().message(), HasSubstr(path + ":3:")) << body;
  }
}

TEST_F(IoTest, TdtkConvertsCentimetresAndReadsThePose) {
  const std::string path = Write("scan007.3d", "100 -50 250\n1 2 3\n");
  Write("scan007.pose", "10 20 -30\n0 90 0\n");  // Degrees, as 3DTK writes them.
  const auto cloud = Read3dtk(path);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_FALSE(cloud->HasField("reflectance"));
  const Points points = *ReadPoints(*cloud);
  EXPECT_TRUE(points[0].isApprox(Eigen::Vector3f(1.0f, -0.5f, 2.5f)));
  EXPECT_TRUE(points[1].isApprox(Eigen::Vector3f(0.01f, 0.02f, 0.03f)));
  EXPECT_TRUE(cloud->sensor_origin.translation().isApprox(Eigen::Vector3d(0.1, 0.2, -0.3)));
  // A quarter turn about y maps the scanner's x axis onto -z.
  EXPECT_TRUE((cloud->sensor_origin.linear() * Eigen::Vector3d::UnitX())
                  .isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
}

TEST_F(IoTest, TdtkRotationOrderIsXThenYThenZ) {
  const std::string path = Write("scan008.3d", "0 0 0\n");
  Write("scan008.pose", "0 0 0\n10 20 30\n");
  const auto cloud = Read3dtk(path);
  ASSERT_TRUE(cloud.ok());
  const double k = M_PI / 180;
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(10 * k, Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(20 * k, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(30 * k, Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix();
  EXPECT_TRUE(cloud->sensor_origin.linear().isApprox(expected, 1e-12));
  // 3DTK's EulerToMatrix4 puts sin(theta_y) in element 8 of its column-major matrix.
  EXPECT_NEAR(cloud->sensor_origin.linear()(0, 2), std::sin(20 * k), 1e-12);
}

TEST_F(IoTest, TdtkReflectanceAndMissingPose) {
  const auto cloud = Read3dtk(Write("r.3d", "100 0 0 0.5\n0 100 0 -3\n"));
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_EQ(*ReadFloatField(*cloud, "reflectance"), (std::vector<float>{0.5f, -3.0f}));
  EXPECT_TRUE(cloud->sensor_origin.isApprox(Eigen::Isometry3d::Identity()));
}

TEST_F(IoTest, TdtkErrorsNameFileAndLine) {
  const std::string mixed = Write("m.3d", "1 2 3\n4 5 6 7\n");
  EXPECT_THAT(Read3dtk(mixed).status().message(), HasSubstr(mixed + ":2: expected 3 numbers"));
  const std::string short_line = Write("s.3d", "1 2\n");
  EXPECT_THAT(Read3dtk(short_line).status().message(), HasSubstr(short_line + ":1:"));
  const std::string scan = Write("p.3d", "1 2 3\n");
  const std::string pose = Write("p.pose", "1 2 3\n0 0\n");
  const auto cloud = Read3dtk(scan);
  EXPECT_EQ(cloud.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(cloud.status().message(), HasSubstr(pose + ":2:"));
}

}  // namespace
}  // namespace percept::cloud
