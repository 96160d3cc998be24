// The directories whose files clients may name: TrainRequest.data_paths and
// label_map_path, CloudSource.server_path. A path is resolved with every
// symlink followed and must then lie strictly inside one root, so neither
// `..` nor a symlink can reach a file elsewhere. Relative paths are tried
// against each root in order; absolute paths must already point inside one.
#pragma once

#include <filesystem>
#include <string>
#include <vector>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"

namespace percept::server {

class DataRoots {
 public:
  DataRoots() = default;  // No roots: every path is refused.
  // Each root must exist and be a directory (INVALID_ARGUMENT otherwise).
  static absl::StatusOr<DataRoots> Create(const std::vector<std::string>& roots);

  // The canonical path of an existing regular file inside a root. `field`
  // names the request field in messages. INVALID_ARGUMENT: empty or not a
  // regular file; PERMISSION_DENIED: outside every root, or no roots are
  // configured; NOT_FOUND: no such file inside the roots.
  absl::StatusOr<std::filesystem::path> Resolve(absl::string_view path,
                                                absl::string_view field) const;

  const std::vector<std::filesystem::path>& roots() const { return roots_; }

 private:
  bool Inside(const std::filesystem::path& canonical) const;

  std::vector<std::filesystem::path> roots_;  // Canonical.
};

}  // namespace percept::server
