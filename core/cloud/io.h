// Reading and writing clouds. Formats by file extension:
//   .pcd                PCL's PCD, ascii / binary / binary_compressed (read and write)
//   .ply                PLY, ascii or binary (read and write)
//   .xyz_label_conf     Oakland 3D: '#' header lines, then "x y z label conf"
//                       (read); fields x y z (float32), label (int32),
//                       confidence (float32)
//   .3d                 3DTK scan, "x y z [reflectance]" per line in
//                       centimetres, converted to metres; the sibling
//                       .pose file (translation cm, Euler angles deg) sets
//                       sensor_origin (read)
// Every reader validates what it reads and names the file and line or field
// on error; none throws. A missing file is NOT_FOUND, a malformed one
// INVALID_ARGUMENT. PCD and PLY headers are checked against the file size
// before PCL parses them, so a corrupt header cannot crash the reader or make
// it allocate what the header claims.
//
// 3DTK: points stay in the scanner frame, in 3DTK's own axes (left-handed,
// y up), only scaled to metres. sensor_origin is the scan pose in the world:
// translation = line 1 / 100 and rotation R = Rx(tx) * Ry(ty) * Rz(tz) from
// line 2 (tx ty tz, degrees as 3DTK writes them), i.e. world = R * p + t, the matrix of 3DTK's
// EulerToMatrix4. Without a .pose file sensor_origin is the identity.
//
// Writers keep every field, datatype and count, the organization
// (height/width) and sensor_origin. ASCII output prints enough digits to read
// back every float exactly. PCL cannot write a PLY without points, so
// WritePly refuses an empty cloud (INVALID_ARGUMENT); empty PCDs are fine.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::cloud {

enum class PcdEncoding { kAscii, kBinary, kBinaryCompressed };

absl::StatusOr<PointCloud> ReadCloud(const std::string& path);
absl::StatusOr<PointCloud> ReadPcd(const std::string& path);
absl::StatusOr<PointCloud> ReadPly(const std::string& path);
absl::StatusOr<PointCloud> ReadOakland(const std::string& path);
absl::StatusOr<PointCloud> Read3dtk(const std::string& path);

// Writes by extension (.pcd or .ply). PCD is written binary_compressed unless
// an encoding is given.
absl::Status WriteCloud(const PointCloud& cloud, const std::string& path);
absl::Status WritePcd(const PointCloud& cloud, const std::string& path,
                      PcdEncoding encoding = PcdEncoding::kBinaryCompressed);
absl::Status WritePly(const PointCloud& cloud, const std::string& path, bool binary = true);

// A triangle mesh as binary PLY (vertex x y z float32, face vertex_indices);
// INVALID_ARGUMENT for an index outside the vertices.
absl::Status WritePlyMesh(const Points& vertices,
                          const std::vector<std::array<uint32_t, 3>>& triangles,
                          const std::string& path);

}  // namespace percept::cloud
