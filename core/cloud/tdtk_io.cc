#include <cmath>
#include <cstring>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "core/cloud/io.h"
#include "core/cloud/text_scanner.h"

namespace percept::cloud {
namespace {

constexpr double kMetresPerCm = 0.01;
constexpr double kRadiansPerDegree = M_PI / 180.0;

absl::StatusOr<Eigen::Isometry3d> ReadPose(const std::string& path) {
  absl::StatusOr<std::string> text = internal::ReadFileText(path);
  if (!text.ok()) return text.status();
  internal::TextScanner scanner(*text);
  double values[2][3];
  for (auto& row : values) {
    if (!scanner.NextLine() || !scanner.Next(row[0]) || !scanner.Next(row[1]) ||
        !scanner.Next(row[2]) || !scanner.AtLineEnd()) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ":", scanner.line_number(), ": expected 3 numbers (translation cm, angles deg)"));
    }
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(values[0][0], values[0][1], values[0][2]) * kMetresPerCm;
  const double* angle = values[1];
  pose.linear() = (Eigen::AngleAxisd(angle[0] * kRadiansPerDegree, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(angle[1] * kRadiansPerDegree, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(angle[2] * kRadiansPerDegree, Eigen::Vector3d::UnitZ()))
                      .toRotationMatrix();
  return pose;
}

// Parses "x y z [reflectance]" lines; the first line fixes the column count.
absl::Status ReadScanPoints(const std::string& path, std::vector<float>& values, int& columns) {
  absl::StatusOr<std::string> text = internal::ReadFileText(path);
  if (!text.ok()) return text.status();
  values.reserve(text->size() / 8);
  internal::TextScanner scanner(*text);
  columns = 0;
  while (scanner.NextLine()) {
    int n = 0;
    float value = 0.0f;
    while (n < 4 && !scanner.AtLineEnd() && scanner.Next(value)) {
      values.push_back(value);
      ++n;
    }
    if (columns == 0 && n >= 3) columns = n;
    if (n != columns || !scanner.AtLineEnd()) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ":", scanner.line_number(), ": expected ",
          columns == 0 ? "3 or 4" : std::to_string(columns), " numbers (x y z [reflectance], cm)"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PointCloud> Read3dtk(const std::string& path) {
  std::vector<float> values;
  int columns = 0;
  if (absl::Status status = ReadScanPoints(path, values, columns); !status.ok()) return status;
  std::vector<std::pair<std::string, DataType>> fields = {
      {"x", DataType::kFloat32}, {"y", DataType::kFloat32}, {"z", DataType::kFloat32}};
  if (columns == 4) fields.emplace_back("reflectance", DataType::kFloat32);
  const size_t n = columns == 0 ? 0 : values.size() / columns;
  PointCloud cloud = MakeCloud(static_cast<uint32_t>(n), 1, fields);
  cloud.is_dense = true;
  for (size_t i = 0; i < n; ++i) {
    float* point = &values[i * columns];
    for (int a = 0; a < 3; ++a) {
      point[a] *= static_cast<float>(kMetresPerCm);
      if (!std::isfinite(point[a])) cloud.is_dense = false;
    }
  }
  if (!values.empty()) std::memcpy(cloud.data.data(), values.data(), cloud.data.size());
  const std::string pose_path = std::filesystem::path(path).replace_extension(".pose").string();
  if (std::filesystem::exists(pose_path)) {
    absl::StatusOr<Eigen::Isometry3d> pose = ReadPose(pose_path);
    if (!pose.ok()) return pose.status();
    cloud.sensor_origin = *pose;
  }
  return cloud;
}

}  // namespace percept::cloud
