#include "clients/cli/classes.h"

#include <filesystem>
#include <fstream>
#include <set>

#include "absl/strings/str_cat.h"

namespace percept::render {
namespace {

bool AreClassIndices(const std::vector<int32_t>& labels, const cloud::LabelMap& map) {
  std::set<int32_t> distinct(labels.begin(), labels.end());
  for (int32_t l : distinct) {
    if (l < -1 || l >= map.num_classes() || map.ClassOf(l) >= 0) return false;
  }
  return true;
}

}  // namespace

std::string ClassesSidecarPath(const std::string& cloud_path) {
  return cloud_path + ".classes.txt";
}

absl::Status WriteClassNames(const std::string& path, const std::vector<std::string>& names) {
  std::ofstream out(path, std::ios::trunc);
  for (const auto& name : names) out << name << "\n";
  out.close();
  if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::string>> ReadClassNames(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) names.push_back(line);
  }
  return names;
}

absl::StatusOr<std::optional<Classes>> ResolveClasses(const cloud::PointCloud& cloud,
                                                      const std::string& cloud_path,
                                                      const cloud::LabelMap* map) {
  if (!cloud.HasField("label")) return std::nullopt;
  auto labels = cloud::ReadIntField(cloud, "label");
  if (!labels.ok()) return labels.status();
  Classes classes;
  classes.labels = std::move(*labels);
  const std::string sidecar = ClassesSidecarPath(cloud_path);
  if (std::filesystem::exists(sidecar)) {
    auto names = ReadClassNames(sidecar);
    if (!names.ok()) return names.status();
    classes.names = std::move(*names);
    return classes;
  }
  cloud::LabelMap identity;
  if (!map) {
    std::vector<int32_t> ids;
    for (int32_t l : classes.labels) {
      if (l >= 0) ids.push_back(l);
    }
    identity = cloud::LabelMap::Identity(ids);
    map = &identity;
  }
  classes.names = map->class_names();
  if (!AreClassIndices(classes.labels, *map)) {
    for (int32_t& l : classes.labels) l = map->ClassOf(l);
  }
  return classes;
}

}  // namespace percept::render
