// PointCloud: a cloud in the memory layout of ROS sensor_msgs/PointCloud2
// (named fields at byte offsets inside a fixed point_step, rows of row_step
// bytes, little-endian). It is the one cloud type of percept: readers produce
// it, the wire message converts to it without re-packing, and methods read
// the fields they need through the accessors below.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace percept::cloud {

// Values are those of sensor_msgs/PointField.
enum class DataType : uint8_t {
  kInt8 = 1,
  kUint8 = 2,
  kInt16 = 3,
  kUint16 = 4,
  kInt32 = 5,
  kUint32 = 6,
  kFloat32 = 7,
  kFloat64 = 8,
};

// Bytes per element; 0 for a value outside the enum.
size_t SizeOf(DataType type);
std::string_view DataTypeName(DataType type);

struct Field {
  std::string name;
  uint32_t offset = 0;  // Bytes from the start of a point.
  DataType datatype = DataType::kFloat32;
  uint32_t count = 1;  // Elements.
};

using Points = std::vector<Eigen::Vector3f>;

struct PointCloud {
  std::string frame_id;
  uint32_t height = 1;  // Rows; > 1 means organized.
  uint32_t width = 0;   // Points per row.
  std::vector<Field> fields;
  uint32_t point_step = 0;
  uint32_t row_step = 0;
  std::vector<uint8_t> data;  // height * row_step bytes.
  bool is_dense = false;
  Eigen::Isometry3d sensor_origin = Eigen::Isometry3d::Identity();
  int64_t stamp_ns = 0;

  size_t size() const { return static_cast<size_t>(width) * height; }
  bool empty() const { return size() == 0; }
  bool organized() const { return height > 1; }

  // nullptr when absent.
  const Field* FindField(std::string_view name) const;
  bool HasField(std::string_view name) const { return FindField(name); }

  // Start of point i (row-major over height x width). Requires a valid cloud.
  const uint8_t* PointData(size_t i) const;
  uint8_t* PointData(size_t i);

  // Checks the layout: point_step > 0, row_step >= width * point_step, data
  // size == height * row_step, every field fits inside point_step with a
  // known datatype and count >= 1, no duplicate names, width * height and
  // the byte sizes do not overflow. The message names the offending field.
  absl::Status Validate() const;
};

// A packed, zero-filled cloud with the given fields in order (count 1 each).
PointCloud MakeCloud(uint32_t width, uint32_t height,
                     const std::vector<std::pair<std::string, DataType>>& fields);

// An unorganized cloud with float32 x y z from `points`.
PointCloud FromPoints(const Points& points);

// x, y, z of every point (any numeric field type, converted to float).
// NaN coordinates are kept. Errors when a coordinate field is missing.
absl::StatusOr<Points> ReadPoints(const PointCloud& cloud);

// Element 0 of field `name` for every point, converted.
absl::StatusOr<std::vector<float>> ReadFloatField(const PointCloud& cloud, std::string_view name);
absl::StatusOr<std::vector<int32_t>> ReadIntField(const PointCloud& cloud, std::string_view name);

// Returns a copy of `cloud` with a field appended (or overwritten when a
// field of that name and type already exists). values.size() must equal
// cloud.size().
absl::StatusOr<PointCloud> WithField(const PointCloud& cloud, std::string_view name, DataType type,
                                     const std::vector<double>& values);

// A copy with the fields laid out back to back in offset order (no padding
// inside a point, row_step == width * point_step). Writers use it; it also
// makes a cloud compact before sending. Requires a valid cloud.
PointCloud Pack(const PointCloud& cloud);

// Indices of the points whose x, y, z are all finite.
std::vector<uint32_t> FiniteIndices(const Points& points);

}  // namespace percept::cloud
