#include "tests/core/cloud/test_util.h"

#include <cstdlib>
#include <cstring>
#include <limits>

namespace percept::cloud::testing {

void TempDirTest::SetUp() {
  std::string pattern = ::testing::TempDir() + "/percept_cloud_XXXXXX";
  ASSERT_NE(mkdtemp(pattern.data()), nullptr);
  dir_ = pattern;
}

void TempDirTest::TearDown() {
  std::error_code error;
  std::filesystem::remove_all(dir_, error);
}

std::optional<std::filesystem::path> SharedData(const std::string& sub) {
  const char* root = std::getenv("PERCEPT_SHARED_DATA");
  if (root == nullptr || *root == '\0') return std::nullopt;
  const std::filesystem::path path = std::filesystem::path(root) / sub;
  if (!std::filesystem::is_directory(path)) return std::nullopt;
  return path;
}

PointCloud AllTypesCloud() {
  PointCloud cloud = MakeCloud(5, 3,
                               {{"x", DataType::kFloat32},
                                {"y", DataType::kFloat32},
                                {"z", DataType::kFloat32},
                                {"i8", DataType::kInt8},
                                {"u8", DataType::kUint8},
                                {"i16", DataType::kInt16},
                                {"u16", DataType::kUint16},
                                {"i32", DataType::kInt32},
                                {"u32", DataType::kUint32},
                                {"f64", DataType::kFloat64}});
  // Re-lay rows with 7 bytes of padding each.
  PointCloud padded = cloud;
  padded.row_step = cloud.row_step + 7;
  padded.data.assign(static_cast<size_t>(padded.row_step) * padded.height, 0xAB);
  std::vector<double> values(cloud.size());
  for (const Field& field : cloud.fields) {
    for (size_t i = 0; i < values.size(); ++i) {
      const double sign = (i % 2 == 0) ? 1.0 : -1.0;
      values[i] = field.datatype == DataType::kFloat32 || field.datatype == DataType::kFloat64
                      ? sign * (0.125 + 1.7 * static_cast<double>(i)) + field.offset
                      : sign * static_cast<double>(i * 7 + field.offset);
    }
    if (field.name == "x") values[4] = std::numeric_limits<double>::quiet_NaN();
    padded = *WithField(padded, field.name, field.datatype, values);
  }
  return padded;
}

void ExpectSameContent(const PointCloud& expected, const PointCloud& actual) {
  ASSERT_EQ(expected.width, actual.width);
  ASSERT_EQ(expected.height, actual.height);
  ASSERT_EQ(expected.fields.size(), actual.fields.size());
  for (const Field& e : expected.fields) {
    const Field* a = actual.FindField(e.name);
    ASSERT_NE(a, nullptr) << e.name;
    ASSERT_EQ(static_cast<int>(e.datatype), static_cast<int>(a->datatype)) << e.name;
    ASSERT_EQ(e.count, a->count) << e.name;
    const size_t bytes = SizeOf(e.datatype) * e.count;
    for (size_t i = 0; i < expected.size(); ++i) {
      ASSERT_EQ(
          0, std::memcmp(expected.PointData(i) + e.offset, actual.PointData(i) + a->offset, bytes))
          << "field " << e.name << " point " << i;
    }
  }
}

}  // namespace percept::cloud::testing
