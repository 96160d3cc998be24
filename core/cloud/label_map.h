// LabelMap: maps a dataset's raw label ids (e.g. Oakland's fine ids) onto the
// classes a model learns. Loaded from a text file so that a task's class
// grouping is data, not code (data/label_maps/oakland5.txt ships the
// standard 5-class Oakland task).
//
// File format, one class per line, in class order; '#' starts a comment:
//   wire    1100 1101 1102 1105
//   facade  1400-1420
// Ranges are inclusive. An id may belong to one class only.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::cloud {

class LabelMap {
 public:
  LabelMap() = default;

  static absl::StatusOr<LabelMap> Parse(std::string_view text, std::string name = "");
  static absl::StatusOr<LabelMap> Load(const std::string& path);
  // Every distinct id becomes a class of its own, named by the id.
  static LabelMap Identity(const std::vector<int32_t>& ids);
  // Builds from class names and their source ids; errors on a duplicate id.
  static absl::StatusOr<LabelMap> FromClasses(
      std::string name, const std::vector<std::pair<std::string, std::vector<int32_t>>>& classes);

  const std::string& name() const { return name_; }
  const std::vector<std::string>& class_names() const { return class_names_; }
  int num_classes() const { return static_cast<int>(class_names_.size()); }
  // The ids of class k, sorted.
  std::vector<int32_t> SourceIds(int k) const;
  // Class index of a raw id, or -1 when unmapped (ignored in training/scoring).
  int32_t ClassOf(int32_t source_id) const;
  std::string ToText() const;

 private:
  std::string name_;
  std::vector<std::string> class_names_;
  std::unordered_map<int32_t, int32_t> class_of_;
};

// A cloud with a class index per point (-1: ignored), for training and scoring.
struct LabeledCloud {
  PointCloud cloud;
  std::vector<int32_t> labels;
  std::string source;  // File name or "inline #i", for messages.
};

// OK when `labels` has one entry per point (`points`) and each is -1 or a
// class index below `classes`; INVALID_ARGUMENT naming `source` otherwise.
absl::Status CheckClassLabels(const std::vector<int32_t>& labels, size_t points, int classes,
                              const std::string& source);

// Applies `map` to the cloud's raw `label` field.
absl::StatusOr<LabeledCloud> ApplyLabelMap(PointCloud cloud, const LabelMap& map,
                                           std::string source = "");

}  // namespace percept::cloud
