#include "server/base/data_roots.h"

#include <system_error>

#include "absl/strings/str_cat.h"

namespace percept::server {
namespace fs = std::filesystem;

namespace {

bool IsStrictlyUnder(const fs::path& path, const fs::path& root) {
  const fs::path relative = path.lexically_relative(root);
  return !relative.empty() && relative != "." && *relative.begin() != "..";
}

}  // namespace

absl::StatusOr<DataRoots> DataRoots::Create(const std::vector<std::string>& roots) {
  DataRoots result;
  for (const auto& root : roots) {
    std::error_code error;
    const fs::path canonical = fs::canonical(root, error);
    if (error || !fs::is_directory(canonical, error)) {
      return absl::InvalidArgumentError(
          absl::StrCat("data root '", root, "' is not an existing directory"));
    }
    result.roots_.push_back(canonical);
  }
  return result;
}

bool DataRoots::Inside(const fs::path& canonical) const {
  for (const auto& root : roots_) {
    if (IsStrictlyUnder(canonical, root)) return true;
  }
  return false;
}

absl::StatusOr<fs::path> DataRoots::Resolve(absl::string_view path, absl::string_view field) const {
  if (path.empty()) return absl::InvalidArgumentError(absl::StrCat(field, ": empty path"));
  if (path.find('\0') != absl::string_view::npos) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": path contains a NUL byte"));
  }
  const auto outside = [&] {
    return absl::PermissionDeniedError(
        absl::StrCat(field, ": '", path, "' is outside the server's data roots"));
  };
  if (roots_.empty()) {
    return absl::PermissionDeniedError(
        absl::StrCat(field, ": the server has no data roots (--data-root), so it reads no files"));
  }
  const fs::path requested{std::string(path)};
  std::vector<fs::path> candidates;
  if (requested.is_absolute()) {
    candidates.push_back(requested);
  } else {
    for (const auto& root : roots_) candidates.push_back(root / requested);
  }
  bool escaped = false;
  for (const auto& candidate : candidates) {
    std::error_code error;
    const fs::path weak = fs::weakly_canonical(candidate, error);
    if (error || !Inside(weak)) {
      escaped = true;
      continue;
    }
    const fs::path canonical = fs::canonical(candidate, error);
    if (error) continue;
    if (!Inside(canonical)) {
      escaped = true;
      continue;
    }
    if (!fs::is_regular_file(canonical, error)) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": '", path, "' is not a regular file"));
    }
    return canonical;
  }
  if (escaped) return outside();
  return absl::NotFoundError(absl::StrCat(field, ": no file '", path, "' in the data roots"));
}

}  // namespace percept::server
