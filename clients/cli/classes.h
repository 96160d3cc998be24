// Which class each point of a cloud file belongs to, for pictures.
//
// `percept label` writes class indices into the `label` field and the class
// names beside the file, one per line, in "<file>.classes.txt" (PCD has no
// place for them). A raw-labeled file (Oakland, the demo scene) is mapped to
// classes with a label map. ResolveClasses decides in this order:
//   1. a sidecar exists: labels are class indices, named by the sidecar;
//   2. a label map is given: labels are raw ids mapped by it, unless every
//      label is already a class index of it (in [-1, classes) and none a
//      source id of the map), in which case the map only names them;
//   3. otherwise every distinct label value is a class named by its value.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "clients/cli/render.h"
#include "core/cloud/label_map.h"
#include "core/cloud/point_cloud.h"

namespace percept::render {

std::string ClassesSidecarPath(const std::string& cloud_path);

absl::Status WriteClassNames(const std::string& path, const std::vector<std::string>& names);
absl::StatusOr<std::vector<std::string>> ReadClassNames(const std::string& path);

// The classes of `cloud` read from `cloud_path`; nullopt when it has no
// `label` field. `map` may be null.
absl::StatusOr<std::optional<Classes>> ResolveClasses(const cloud::PointCloud& cloud,
                                                      const std::string& cloud_path,
                                                      const cloud::LabelMap* map);

}  // namespace percept::render
