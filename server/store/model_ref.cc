#include "server/store/model_ref.h"

#include <algorithm>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace percept::server {

namespace {

bool NameChar(char c) { return absl::ascii_isalnum(c) || c == '.' || c == '_' || c == '-'; }

}  // namespace

absl::Status ValidateModelName(absl::string_view name, absl::string_view field) {
  if (name.empty())
    return absl::InvalidArgumentError(absl::StrCat(field, ": a model name is required"));
  const auto bad = [&](absl::string_view why) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": invalid model name '",
                                                   absl::CEscape(name.substr(0, 80)), "': ", why));
  };
  if (name.size() > 64) return bad("longer than 64 characters");
  if (!absl::ascii_isalnum(name.front())) return bad("must start with a letter or digit");
  for (char c : name) {
    if (!NameChar(c)) return bad("only letters, digits, '.', '_' and '-' are allowed");
  }
  return absl::OkStatus();
}

std::string ModelKey::ToString() const {
  return version == 0 ? name : absl::StrCat(name, ":", version);
}

absl::StatusOr<ModelKey> ParseModelRef(const v1::ModelRef& ref, absl::string_view field) {
  const std::string prefix = field.empty() ? "" : absl::StrCat(field, ".");
  ModelKey key{ref.name(), ref.version()};
  const auto colon = ref.name().rfind(':');
  if (colon != std::string::npos) {
    key.name = ref.name().substr(0, colon);
    const absl::string_view text = absl::string_view(ref.name()).substr(colon + 1);
    uint64_t version = 0;
    const bool digits = !text.empty() && std::all_of(text.begin(), text.end(), absl::ascii_isdigit);
    if (!digits || !absl::SimpleAtoi(text, &version) || version == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(prefix, "name: '", text, "' after ':' is not a version number >= 1"));
    }
    if (ref.version() != 0 && ref.version() != version) {
      return absl::InvalidArgumentError(absl::StrCat(prefix, "version: ", ref.version(),
                                                     " contradicts the name's version ", version));
    }
    key.version = version;
  }
  if (auto status = ValidateModelName(key.name, prefix + "name"); !status.ok()) {
    return status;
  }
  return key;
}

}  // namespace percept::server
