// Named, overridable option fields: the `--param KEY=VALUE` of `percept sim`
// and of any caller that configures scenes and sensors from text. An
// options struct lists its fields with Params(); SetParam parses a value
// into the named field (the caller validates the struct afterwards).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "absl/status/status.h"

namespace percept::sim {

struct Param {
  std::string name;
  std::variant<double*, int*, bool*, uint64_t*, std::string*> field;
};
using ParamList = std::vector<Param>;

// Sets the field named `key` of `params` from `value` (numbers; booleans as
// true/false/1/0; strings as given). INVALID_ARGUMENT naming the key on a malformed value;
// NOT_FOUND when no field has that name.
absl::Status SetParam(const ParamList& params, std::string_view key, std::string_view value);

// "a, b, c": the names, for messages.
std::string ParamNames(const ParamList& params);

}  // namespace percept::sim
