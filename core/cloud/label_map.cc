#include "core/cloud/label_map.h"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace percept::cloud {
namespace {

using Classes = std::vector<std::pair<std::string, std::vector<int32_t>>>;

// Guards against a typo such as "1-2000000000" allocating gigabytes.
constexpr int64_t kMaxRangeSize = 1'000'000;

bool ParseInt(absl::string_view text, int32_t& value) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  return error == std::errc() && end == text.data() + text.size();
}

// Appends the ids of "17" or "1400-1420" to `ids`.
absl::Status ParseIds(absl::string_view token, std::vector<int32_t>& ids) {
  const size_t dash = token.find('-', 1);
  int32_t low = 0;
  int32_t high = 0;
  const bool ok = dash == absl::string_view::npos ? ParseInt(token, low) && ParseInt(token, high)
                                                  : ParseInt(token.substr(0, dash), low) &&
                                                        ParseInt(token.substr(dash + 1), high);
  if (!ok) return absl::InvalidArgumentError(absl::StrCat("bad id or range '", token, "'"));
  if (low > high) {
    return absl::InvalidArgumentError(absl::StrCat("bad range '", token, "': start > end"));
  }
  if (int64_t{high} - low >= kMaxRangeSize) {
    return absl::InvalidArgumentError(
        absl::StrCat("range '", token, "' spans more than ", kMaxRangeSize, " ids"));
  }
  for (int64_t id = low; id <= high; ++id) ids.push_back(static_cast<int32_t>(id));
  return absl::OkStatus();
}

absl::StatusOr<Classes> ParseClasses(absl::string_view text, absl::string_view where) {
  Classes classes;
  std::unordered_map<int32_t, size_t> owner;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    line = line.substr(0, line.find('#'));
    std::vector<absl::string_view> tokens =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (tokens.empty()) continue;
    const auto error = [&](absl::string_view message) {
      return absl::InvalidArgumentError(absl::StrCat(where, " line ", line_number, ": ", message));
    };
    const std::string name(tokens[0]);
    if (tokens.size() == 1) return error(absl::StrCat("class '", name, "' has no ids"));
    for (const auto& [other, unused] : classes) {
      if (other == name) return error(absl::StrCat("duplicate class '", name, "'"));
    }
    std::vector<int32_t> ids;
    for (size_t t = 1; t < tokens.size(); ++t) {
      if (absl::Status status = ParseIds(tokens[t], ids); !status.ok()) {
        return error(status.message());
      }
    }
    for (int32_t id : ids) {
      const auto [it, inserted] = owner.emplace(id, classes.size());
      if (!inserted) {
        return error(absl::StrCat("id ", id, " of class '", name, "' already belongs to class '",
                                  classes[it->second].first, "'"));
      }
    }
    classes.emplace_back(name, std::move(ids));
  }
  if (classes.empty()) return absl::InvalidArgumentError(absl::StrCat(where, ": no classes"));
  return classes;
}

// "1 2 3 5" -> "1-3 5"
std::string FormatIds(const std::vector<int32_t>& ids) {
  std::string text;
  for (size_t i = 0; i < ids.size();) {
    size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    absl::StrAppend(&text, text.empty() ? "" : " ", ids[i]);
    if (j > i) absl::StrAppend(&text, "-", ids[j]);
    i = j + 1;
  }
  return text;
}

}  // namespace

absl::StatusOr<LabelMap> LabelMap::Parse(std::string_view text, std::string name) {
  const std::string where = name.empty() ? "label map" : absl::StrCat("label map '", name, "'");
  absl::StatusOr<Classes> classes =
      ParseClasses(absl::string_view(text.data(), text.size()), where);
  if (!classes.ok()) return classes.status();
  return FromClasses(std::move(name), *classes);
}

absl::StatusOr<LabelMap> LabelMap::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open label map ", path));
  std::ostringstream text;
  text << in.rdbuf();
  absl::StatusOr<Classes> classes = ParseClasses(text.str(), path);
  if (!classes.ok()) return classes.status();
  return FromClasses(std::filesystem::path(path).stem().string(), *classes);
}

LabelMap LabelMap::Identity(const std::vector<int32_t>& ids) {
  std::vector<int32_t> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  LabelMap map;
  map.name_ = "identity";
  for (int32_t id : sorted) {
    map.class_of_.emplace(id, static_cast<int32_t>(map.class_names_.size()));
    map.class_names_.push_back(std::to_string(id));
  }
  return map;
}

absl::StatusOr<LabelMap> LabelMap::FromClasses(std::string name, const Classes& classes) {
  LabelMap map;
  map.name_ = std::move(name);
  std::unordered_set<std::string_view> names;
  for (const auto& [class_name, ids] : classes) {
    const auto k = static_cast<int32_t>(map.class_names_.size());
    if (class_name.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("label map class ", k, ": empty name"));
    }
    if (!names.insert(class_name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("label map class '", class_name, "': duplicate name"));
    }
    for (int32_t id : ids) {
      const auto [it, inserted] = map.class_of_.emplace(id, k);
      if (!inserted && it->second != k) {
        return absl::InvalidArgumentError(absl::StrCat("label map class '", class_name, "': id ",
                                                       id, " already belongs to class '",
                                                       map.class_names_[it->second], "'"));
      }
    }
    map.class_names_.push_back(class_name);
  }
  return map;
}

std::vector<int32_t> LabelMap::SourceIds(int k) const {
  std::vector<int32_t> ids;
  for (const auto& [id, cls] : class_of_) {
    if (cls == k) ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

int32_t LabelMap::ClassOf(int32_t source_id) const {
  const auto it = class_of_.find(source_id);
  return it == class_of_.end() ? -1 : it->second;
}

std::string LabelMap::ToText() const {
  std::string text;
  if (!name_.empty()) absl::StrAppend(&text, "# ", name_, "\n");
  for (int k = 0; k < num_classes(); ++k) {
    absl::StrAppend(&text, class_names_[k], " ", FormatIds(SourceIds(k)), "\n");
  }
  return text;
}

absl::StatusOr<LabeledCloud> ApplyLabelMap(PointCloud cloud, const LabelMap& map,
                                           std::string source) {
  absl::StatusOr<std::vector<int32_t>> raw = ReadIntField(cloud, "label");
  if (!raw.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source.empty() ? "cloud" : source, ": ", raw.status().message()));
  }
  std::vector<int32_t> labels = std::move(*raw);
  for (int32_t& label : labels) label = map.ClassOf(label);
  return LabeledCloud{std::move(cloud), std::move(labels), std::move(source)};
}

absl::Status CheckClassLabels(const std::vector<int32_t>& labels, size_t points, int classes,
                              const std::string& source) {
  if (labels.size() != points) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": ", labels.size(), " labels for ", points, " points"));
  }
  for (size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] < -1 || labels[i] >= classes) {
      return absl::InvalidArgumentError(absl::StrCat(source, ": label ", labels[i], " of point ", i,
                                                     " is outside [-1, ", classes, ")"));
    }
  }
  return absl::OkStatus();
}

}  // namespace percept::cloud
