#include "core/cloud/io.h"

#include <filesystem>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace percept::cloud {
namespace {

std::string Extension(const std::string& path) {
  return absl::AsciiStrToLower(std::filesystem::path(path).extension().string());
}

}  // namespace

absl::StatusOr<PointCloud> ReadCloud(const std::string& path) {
  const std::string ext = Extension(path);
  if (ext == ".pcd") return ReadPcd(path);
  if (ext == ".ply") return ReadPly(path);
  if (ext == ".xyz_label_conf") return ReadOakland(path);
  if (ext == ".3d") return Read3dtk(path);
  return absl::InvalidArgumentError(absl::StrCat("unknown cloud format of ", path,
                                                 " (expected .pcd, .ply, .xyz_label_conf or .3d)"));
}

absl::Status WriteCloud(const PointCloud& cloud, const std::string& path) {
  const std::string ext = Extension(path);
  if (ext == ".pcd") return WritePcd(cloud, path);
  if (ext == ".ply") return WritePly(cloud, path);
  return absl::InvalidArgumentError(
      absl::StrCat("cannot write ", path, ": expected a .pcd or .ply file name"));
}

}  // namespace percept::cloud
