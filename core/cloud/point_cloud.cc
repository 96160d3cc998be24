#include "core/cloud/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_set>

#include "absl/strings/str_cat.h"

namespace percept::cloud {
namespace {

template <typename T>
T Load(const uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

double LoadDouble(const uint8_t* p, DataType type) {
  switch (type) {
    case DataType::kInt8:
      return Load<int8_t>(p);
    case DataType::kUint8:
      return Load<uint8_t>(p);
    case DataType::kInt16:
      return Load<int16_t>(p);
    case DataType::kUint16:
      return Load<uint16_t>(p);
    case DataType::kInt32:
      return Load<int32_t>(p);
    case DataType::kUint32:
      return Load<uint32_t>(p);
    case DataType::kFloat32:
      return Load<float>(p);
    case DataType::kFloat64:
      return Load<double>(p);
  }
  return 0.0;
}

template <typename T>
void StoreInt(uint8_t* p, double value) {
  T stored = 0;
  if (!std::isnan(value)) {
    const double clamped = std::clamp(value, static_cast<double>(std::numeric_limits<T>::min()),
                                      static_cast<double>(std::numeric_limits<T>::max()));
    stored = static_cast<T>(std::llround(clamped));
  }
  std::memcpy(p, &stored, sizeof(T));
}

template <typename T>
void StoreFloat(uint8_t* p, double value) {
  const T stored = static_cast<T>(value);
  std::memcpy(p, &stored, sizeof(T));
}

void StoreDouble(uint8_t* p, DataType type, double value) {
  switch (type) {
    case DataType::kInt8:
      return StoreInt<int8_t>(p, value);
    case DataType::kUint8:
      return StoreInt<uint8_t>(p, value);
    case DataType::kInt16:
      return StoreInt<int16_t>(p, value);
    case DataType::kUint16:
      return StoreInt<uint16_t>(p, value);
    case DataType::kInt32:
      return StoreInt<int32_t>(p, value);
    case DataType::kUint32:
      return StoreInt<uint32_t>(p, value);
    case DataType::kFloat32:
      return StoreFloat<float>(p, value);
    case DataType::kFloat64:
      return StoreFloat<double>(p, value);
  }
}

// Calls f(index, point) for every point, row by row.
template <typename F>
void ForEachPoint(const PointCloud& cloud, F&& f) {
  size_t index = 0;
  for (uint32_t row = 0; row < cloud.height; ++row) {
    const uint8_t* point = cloud.data.data() + static_cast<size_t>(row) * cloud.row_step;
    for (uint32_t col = 0; col < cloud.width; ++col, point += cloud.point_step) {
      f(index++, point);
    }
  }
}

uint64_t FieldBytes(const Field& field) {
  return static_cast<uint64_t>(field.count) * SizeOf(field.datatype);
}

absl::Status ValidateFields(const PointCloud& cloud) {
  if (cloud.fields.empty()) return absl::InvalidArgumentError("cloud.fields: empty");
  std::unordered_set<std::string_view> names;
  for (size_t i = 0; i < cloud.fields.size(); ++i) {
    const Field& field = cloud.fields[i];
    const std::string where = absl::StrCat("cloud.fields[", i, "]");
    if (field.name.empty()) return absl::InvalidArgumentError(absl::StrCat(where, ".name: empty"));
    if (SizeOf(field.datatype) == 0) {
      return absl::InvalidArgumentError(absl::StrCat(where, ".datatype: unknown datatype ",
                                                     static_cast<int>(field.datatype),
                                                     " of field '", field.name, "'"));
    }
    if (field.count == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".count: 0 for field '", field.name, "'"));
    }
    if (!names.insert(field.name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".name: duplicate field '", field.name, "'"));
    }
    const uint64_t bytes = FieldBytes(field);
    if (field.offset + bytes > cloud.point_step) {
      return absl::InvalidArgumentError(
          absl::StrCat("cloud.point_step: ", cloud.point_step, " is smaller than field '",
                       field.name, "' (offset ", field.offset, ", ", bytes, " bytes)"));
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateSizes(const PointCloud& cloud) {
  if (cloud.height == 0 && cloud.width > 0) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.height: 0 with width ", cloud.width,
                                                   " (use 1 for an unorganized cloud)"));
  }
  if (cloud.width == 0 && cloud.height > 1) {  // Found by fuzz/cloud_proto_fuzz.cc: rows
    // without points cost a loop over billions of empty rows downstream.
    return absl::InvalidArgumentError(absl::StrCat("cloud.width: 0 with height ", cloud.height,
                                                   " (an empty cloud has height 1)"));
  }
  uint64_t row_bytes = 0;
  if (__builtin_mul_overflow(static_cast<uint64_t>(cloud.width), cloud.point_step, &row_bytes) ||
      row_bytes > std::numeric_limits<uint32_t>::max()) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.width: ", cloud.width,
                                                   " points of point_step ", cloud.point_step,
                                                   " overflow the 32-bit row_step"));
  }
  if (cloud.row_step < row_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("cloud.row_step: ", cloud.row_step, " is smaller than width * point_step (",
                     cloud.width, " * ", cloud.point_step, " = ", row_bytes, ")"));
  }
  uint64_t total = 0;
  if (__builtin_mul_overflow(static_cast<uint64_t>(cloud.height), cloud.row_step, &total)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cloud.height: ", cloud.height, " rows of row_step ", cloud.row_step, " overflow 64 bits"));
  }
  if (cloud.data.empty() && total > 0) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.data: missing (expected ", total,
                                                   " bytes = height ", cloud.height, " * row_step ",
                                                   cloud.row_step, ")"));
  }
  if (cloud.data.size() != total) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.data: ", cloud.data.size(),
                                                   " bytes, expected height ", cloud.height,
                                                   " * row_step ", cloud.row_step, " = ", total));
  }
  return absl::OkStatus();
}

absl::StatusOr<const Field*> RequireField(const PointCloud& cloud, std::string_view name) {
  if (absl::Status status = cloud.Validate(); !status.ok()) return status;
  const Field* field = cloud.FindField(name);
  if (field == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat("cloud has no field '", std::string(name), "'"));
  }
  return field;
}

// Copies every point's bytes of the fields in `from` to the fields of
// `to` (same names, new offsets); `to` must already have its layout.
void CopyFields(const PointCloud& from, const std::vector<Field>& from_fields, PointCloud& to) {
  ForEachPoint(from, [&](size_t i, const uint8_t* src) {
    uint8_t* dst = to.PointData(i);
    for (size_t f = 0; f < from_fields.size(); ++f) {
      std::memcpy(dst + to.fields[f].offset, src + from_fields[f].offset,
                  FieldBytes(from_fields[f]));
    }
  });
}

// A packed cloud with the metadata of `cloud` and the layout of `fields`
// (offsets rewritten), data zero-filled.
PointCloud PackedLayout(const PointCloud& cloud, std::vector<Field> fields) {
  PointCloud out;
  out.frame_id = cloud.frame_id;
  out.height = cloud.height;
  out.width = cloud.width;
  out.is_dense = cloud.is_dense;
  out.sensor_origin = cloud.sensor_origin;
  out.stamp_ns = cloud.stamp_ns;
  uint32_t offset = 0;
  for (Field& field : fields) {
    field.offset = offset;
    offset += static_cast<uint32_t>(FieldBytes(field));
  }
  out.fields = std::move(fields);
  out.point_step = offset;
  out.row_step = out.width * out.point_step;
  out.data.assign(static_cast<size_t>(out.row_step) * out.height, 0);
  return out;
}

}  // namespace

size_t SizeOf(DataType type) {
  switch (type) {
    case DataType::kInt8:
    case DataType::kUint8:
      return 1;
    case DataType::kInt16:
    case DataType::kUint16:
      return 2;
    case DataType::kInt32:
    case DataType::kUint32:
    case DataType::kFloat32:
      return 4;
    case DataType::kFloat64:
      return 8;
  }
  return 0;
}

std::string_view DataTypeName(DataType type) {
  switch (type) {
    case DataType::kInt8:
      return "int8";
    case DataType::kUint8:
      return "uint8";
    case DataType::kInt16:
      return "int16";
    case DataType::kUint16:
      return "uint16";
    case DataType::kInt32:
      return "int32";
    case DataType::kUint32:
      return "uint32";
    case DataType::kFloat32:
      return "float32";
    case DataType::kFloat64:
      return "float64";
  }
  return "unknown";
}

const Field* PointCloud::FindField(std::string_view name) const {
  for (const Field& field : fields) {
    if (field.name == name) return &field;
  }
  return nullptr;
}

const uint8_t* PointCloud::PointData(size_t i) const {
  return data.data() + (i / width) * row_step + (i % width) * point_step;
}

uint8_t* PointCloud::PointData(size_t i) {
  return data.data() + (i / width) * row_step + (i % width) * point_step;
}

absl::Status PointCloud::Validate() const {
  if (point_step == 0) return absl::InvalidArgumentError("cloud.point_step: 0");
  if (absl::Status status = ValidateFields(*this); !status.ok()) return status;
  return ValidateSizes(*this);
}

PointCloud MakeCloud(uint32_t width, uint32_t height,
                     const std::vector<std::pair<std::string, DataType>>& fields) {
  std::vector<Field> layout;
  layout.reserve(fields.size());
  for (const auto& [name, type] : fields) layout.push_back({name, 0, type, 1});
  PointCloud shape;
  shape.width = width;
  shape.height = height;
  return PackedLayout(shape, std::move(layout));
}

PointCloud FromPoints(const Points& points) {
  PointCloud cloud =
      MakeCloud(static_cast<uint32_t>(points.size()), 1,
                {{"x", DataType::kFloat32}, {"y", DataType::kFloat32}, {"z", DataType::kFloat32}});
  for (size_t i = 0; i < points.size(); ++i) {
    std::memcpy(cloud.data.data() + i * cloud.point_step, points[i].data(), 3 * sizeof(float));
  }
  cloud.is_dense = FiniteIndices(points).size() == points.size();
  return cloud;
}

absl::StatusOr<Points> ReadPoints(const PointCloud& cloud) {
  const Field* axes[3];
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    absl::StatusOr<const Field*> field = RequireField(cloud, names[a]);
    if (!field.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("cloud has no coordinate field '", names[a], "' (x, y and z are required)"));
    }
    axes[a] = *field;
  }
  Points points(cloud.size());
  ForEachPoint(cloud, [&](size_t i, const uint8_t* p) {
    for (int a = 0; a < 3; ++a) {
      points[i][a] = axes[a]->datatype == DataType::kFloat32
                         ? Load<float>(p + axes[a]->offset)
                         : static_cast<float>(LoadDouble(p + axes[a]->offset, axes[a]->datatype));
    }
  });
  return points;
}

absl::StatusOr<std::vector<float>> ReadFloatField(const PointCloud& cloud, std::string_view name) {
  absl::StatusOr<const Field*> field = RequireField(cloud, name);
  if (!field.ok()) return field.status();
  const uint32_t offset = (*field)->offset;
  const DataType type = (*field)->datatype;
  std::vector<float> values(cloud.size());
  ForEachPoint(cloud, [&](size_t i, const uint8_t* p) {
    values[i] = static_cast<float>(LoadDouble(p + offset, type));
  });
  return values;
}

absl::StatusOr<std::vector<int32_t>> ReadIntField(const PointCloud& cloud, std::string_view name) {
  absl::StatusOr<const Field*> field = RequireField(cloud, name);
  if (!field.ok()) return field.status();
  const uint32_t offset = (*field)->offset;
  const DataType type = (*field)->datatype;
  std::vector<int32_t> values(cloud.size());
  const bool is_float = type == DataType::kFloat32 || type == DataType::kFloat64;
  size_t bad = cloud.size();
  ForEachPoint(cloud, [&](size_t i, const uint8_t* p) {
    if (type == DataType::kUint32) {
      values[i] = static_cast<int32_t>(Load<uint32_t>(p + offset));
      return;
    }
    const double value = LoadDouble(p + offset, type);
    if (is_float && !(std::abs(value) <= std::numeric_limits<int32_t>::max())) {
      bad = std::min(bad, i);
      return;
    }
    values[i] = static_cast<int32_t>(std::lround(value));
  });
  if (bad < cloud.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("field '", std::string(name), "' of point ", bad, " is not an int32 value"));
  }
  return values;
}

absl::StatusOr<PointCloud> WithField(const PointCloud& cloud, std::string_view name, DataType type,
                                     const std::vector<double>& values) {
  if (absl::Status status = cloud.Validate(); !status.ok()) return status;
  if (SizeOf(type) == 0) {
    return absl::InvalidArgumentError(absl::StrCat("WithField '", std::string(name),
                                                   "': unknown datatype ", static_cast<int>(type)));
  }
  if (values.size() != cloud.size()) {
    return absl::InvalidArgumentError(absl::StrCat("WithField '", std::string(name),
                                                   "': ", values.size(), " values for ",
                                                   cloud.size(), " points"));
  }
  const Field* existing = cloud.FindField(name);
  if (existing != nullptr && existing->datatype == type) {
    PointCloud out = cloud;
    const uint32_t offset = existing->offset;
    for (size_t i = 0; i < values.size(); ++i)
      StoreDouble(out.PointData(i) + offset, type, values[i]);
    return out;
  }
  std::vector<Field> kept;
  for (const Field& field : cloud.fields) {
    if (field.name != name) kept.push_back(field);
  }
  std::vector<Field> layout = kept;
  layout.push_back({std::string(name), 0, type, 1});
  PointCloud out = PackedLayout(cloud, std::move(layout));
  CopyFields(cloud, kept, out);
  const uint32_t offset = out.fields.back().offset;
  for (size_t i = 0; i < values.size(); ++i)
    StoreDouble(out.PointData(i) + offset, type, values[i]);
  return out;
}

PointCloud Pack(const PointCloud& cloud) {
  std::vector<Field> sorted = cloud.fields;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const Field& a, const Field& b) { return a.offset < b.offset; });
  PointCloud out = PackedLayout(cloud, sorted);
  if (out.point_step == cloud.point_step && out.row_step == cloud.row_step &&
      out.fields.size() == cloud.fields.size() &&
      std::equal(sorted.begin(), sorted.end(), out.fields.begin(),
                 [](const Field& a, const Field& b) { return a.offset == b.offset; })) {
    out.data = cloud.data;
    return out;
  }
  CopyFields(cloud, sorted, out);
  return out;
}

std::vector<uint32_t> FiniteIndices(const Points& points) {
  std::vector<uint32_t> indices;
  indices.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].allFinite()) indices.push_back(static_cast<uint32_t>(i));
  }
  return indices;
}

}  // namespace percept::cloud
