// Model names and references. A name becomes a directory of the store, so it
// is restricted to [A-Za-z0-9][A-Za-z0-9._-]{0,63}: no separators, no
// leading dot, nothing a filesystem reads specially.
#pragma once

#include <cstdint>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "percept/v1/perception.pb.h"

namespace percept::server {

// INVALID_ARGUMENT "<field>: ..." when `name` is not a valid model name.
absl::Status ValidateModelName(absl::string_view name, absl::string_view field);

// A model name and a version; version 0 means the latest ready version.
struct ModelKey {
  std::string name;
  uint64_t version = 0;

  std::string ToString() const;  // "name" or "name:version"
};

// Reads a ModelRef whose name may also carry the version ("name:3"). A
// version given both ways must agree. Messages name "<field>.name" ("name"
// when field is empty).
absl::StatusOr<ModelKey> ParseModelRef(const v1::ModelRef& ref, absl::string_view field);

}  // namespace percept::server
