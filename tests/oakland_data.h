// Where tests and benchmarks find the real Oakland data: Oakland scans under
// $PERCEPT_SHARED_DATA/oakland and the 5-class label map of this source tree
// ($PERCEPT_SOURCE_ROOT, else the tree the benchmark was built from).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace percept::testdata {

// oakland_part3_<part>.xyz_label_conf, or nullopt when it is absent.
inline std::optional<std::filesystem::path> OaklandFile(const std::string& part) {
  const char* shared = std::getenv("PERCEPT_SHARED_DATA");
  if (!shared) return std::nullopt;
  const std::filesystem::path path =
      std::filesystem::path(shared) / "oakland" / ("oakland_part3_" + part + ".xyz_label_conf");
  if (!std::filesystem::exists(path)) return std::nullopt;
  return path;
}

inline std::string OaklandLabelMapPath() {
  const char* root = std::getenv("PERCEPT_SOURCE_ROOT");
  return (std::filesystem::path(root ? root : PERCEPT_SOURCE_DIR) / "data/label_maps/oakland5.txt")
      .string();
}

}  // namespace percept::testdata
