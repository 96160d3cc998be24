#include <exception>
#include <filesystem>
#include <limits>

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include "absl/strings/str_cat.h"
#include "core/cloud/file_guard.h"
#include "core/cloud/io.h"

namespace percept::cloud {
namespace {

// PCD's name for padding bytes.
constexpr std::string_view kPaddingField = "_";

PointCloud FromPcl(const pcl::PCLPointCloud2& blob, const Eigen::Vector4f& origin,
                   const Eigen::Quaternionf& orientation) {
  PointCloud cloud;
  cloud.height = blob.height;
  cloud.width = blob.width;
  for (const pcl::PCLPointField& f : blob.fields) {
    if (f.name == kPaddingField) continue;
    cloud.fields.push_back({f.name, f.offset, static_cast<DataType>(f.datatype), f.count});
  }
  cloud.point_step = blob.point_step;
  cloud.row_step = blob.row_step;
  cloud.data = blob.data;
  cloud.is_dense = blob.is_dense != 0;
  cloud.sensor_origin = Eigen::Isometry3d::Identity();
  cloud.sensor_origin.translation() = origin.head<3>().cast<double>();
  cloud.sensor_origin.linear() = orientation.cast<double>().normalized().toRotationMatrix();
  return cloud;
}

pcl::PCLPointCloud2 ToPcl(const PointCloud& cloud) {
  const PointCloud packed = Pack(cloud);
  pcl::PCLPointCloud2 blob;
  blob.height = packed.height;
  blob.width = packed.width;
  for (const Field& f : packed.fields) {
    pcl::PCLPointField field;
    field.name = f.name;
    field.offset = f.offset;
    field.datatype = static_cast<uint8_t>(f.datatype);
    field.count = f.count;
    blob.fields.push_back(field);
  }
  blob.is_bigendian = false;
  blob.point_step = packed.point_step;
  blob.row_step = packed.row_step;
  blob.data = packed.data;
  blob.is_dense = packed.is_dense;
  return blob;
}

// Digits that print every value of the cloud's float fields exactly.
int Precision(const PointCloud& cloud) {
  for (const Field& f : cloud.fields) {
    if (f.datatype == DataType::kFloat64) return std::numeric_limits<double>::max_digits10;
  }
  return std::numeric_limits<float>::max_digits10;
}

absl::Status CheckReadable(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    return absl::NotFoundError(absl::StrCat("no such file: ", path));
  }
  if (!std::filesystem::is_regular_file(path, error)) {
    return absl::InvalidArgumentError(absl::StrCat("not a regular file: ", path));
  }
  return absl::OkStatus();
}

absl::Status CheckWritable(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code error;
  if (!parent.empty() && !std::filesystem::is_directory(parent, error)) {
    return absl::NotFoundError(
        absl::StrCat("cannot write ", path, ": no directory ", parent.string()));
  }
  return absl::OkStatus();
}

// Runs a PCL reader, turning its return code and exceptions into a status.
template <typename Reader>
absl::StatusOr<PointCloud> ReadWithPcl(const std::string& path, const char* format,
                                       absl::Status (*check_header)(const std::string&)) {
  if (absl::Status status = CheckReadable(path); !status.ok()) return status;
  if (absl::Status status = check_header(path); !status.ok()) return status;
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  int version = 0;
  try {
    Reader reader;
    if (reader.read(path, blob, origin, orientation, version) < 0) {
      return absl::InvalidArgumentError(absl::StrCat("cannot read ", format, " file ", path));
    }
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot read ", format, " file ", path, ": ", e.what()));
  }
  if (blob.is_bigendian) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": big-endian data is not supported"));
  }
  PointCloud cloud = FromPcl(blob, origin, orientation);
  if (absl::Status status = cloud.Validate(); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", status.message()));
  }
  return cloud;
}

// Runs a PCL writer call `write(blob, origin, orientation)` on a validated cloud.
template <typename Write>
absl::Status WriteWithPcl(const PointCloud& cloud, const std::string& path, const char* format,
                          Write write) {
  if (absl::Status status = cloud.Validate(); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("cannot write ", path, ": ", status.message()));
  }
  if (absl::Status status = CheckWritable(path); !status.ok()) return status;
  const Eigen::Vector4f origin(static_cast<float>(cloud.sensor_origin.translation().x()),
                               static_cast<float>(cloud.sensor_origin.translation().y()),
                               static_cast<float>(cloud.sensor_origin.translation().z()), 0.0f);
  const Eigen::Quaternionf orientation(cloud.sensor_origin.rotation().cast<float>());
  try {
    if (write(ToPcl(cloud), origin, orientation) < 0) {
      return absl::InternalError(absl::StrCat("cannot write ", format, " file ", path));
    }
  } catch (const std::exception& e) {
    return absl::InternalError(
        absl::StrCat("cannot write ", format, " file ", path, ": ", e.what()));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PointCloud> ReadPcd(const std::string& path) {
  return ReadWithPcl<pcl::PCDReader>(path, "PCD", &internal::CheckPcdHeader);
}

absl::StatusOr<PointCloud> ReadPly(const std::string& path) {
  return ReadWithPcl<pcl::PLYReader>(path, "PLY", &internal::CheckPlyHeader);
}

absl::Status WritePcd(const PointCloud& cloud, const std::string& path, PcdEncoding encoding) {
  const int precision = Precision(cloud);
  return WriteWithPcl(cloud, path, "PCD",
                      [&](const pcl::PCLPointCloud2& blob, const Eigen::Vector4f& origin,
                          const Eigen::Quaternionf& orientation) {
                        pcl::PCDWriter writer;
                        switch (encoding) {
                          case PcdEncoding::kAscii:
                            return writer.writeASCII(path, blob, origin, orientation, precision);
                          case PcdEncoding::kBinary:
                            return writer.writeBinary(path, blob, origin, orientation);
                          case PcdEncoding::kBinaryCompressed:
                            break;
                        }
                        // PCL refuses to compress nothing.
                        if (blob.data.empty())
                          return writer.writeBinary(path, blob, origin, orientation);
                        return writer.writeBinaryCompressed(path, blob, origin, orientation);
                      });
}

absl::Status WritePly(const PointCloud& cloud, const std::string& path, bool binary) {
  if (cloud.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("cannot write ", path, ": PLY needs points"));
  }
  const int precision = Precision(cloud);
  return WriteWithPcl(cloud, path, "PLY",
                      [&](const pcl::PCLPointCloud2& blob, const Eigen::Vector4f& origin,
                          const Eigen::Quaternionf& orientation) {
                        pcl::PLYWriter writer;
                        return binary
                                   ? writer.writeBinary(path, blob, origin, orientation)
                                   : writer.writeASCII(path, blob, origin, orientation, precision);
                      });
}

absl::Status WritePlyMesh(const Points& vertices,
                          const std::vector<std::array<uint32_t, 3>>& triangles,
                          const std::string& path) {
  pcl::PointCloud<pcl::PointXYZ> points;
  for (const auto& v : vertices) points.push_back(pcl::PointXYZ(v.x(), v.y(), v.z()));
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2(points, mesh.cloud);
  for (const auto& t : triangles) {
    if (t[0] >= vertices.size() || t[1] >= vertices.size() || t[2] >= vertices.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("cannot write ", path, ": a triangle indexes past the vertices"));
    }
    pcl::Vertices face;
    face.vertices = {static_cast<pcl::index_t>(t[0]), static_cast<pcl::index_t>(t[1]),
                     static_cast<pcl::index_t>(t[2])};
    mesh.polygons.push_back(std::move(face));
  }
  if (pcl::io::savePLYFileBinary(path, mesh) != 0) {
    return absl::InternalError(absl::StrCat("cannot write ", path));
  }
  return absl::OkStatus();
}

}  // namespace percept::cloud
