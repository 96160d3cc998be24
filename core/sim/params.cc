#include "core/sim/params.h"

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace percept::sim {
namespace {

// Debian's Abseil has its own string_view.
absl::string_view View(std::string_view s) { return absl::string_view(s.data(), s.size()); }

bool Parse(std::string_view text, double* out) { return absl::SimpleAtod(View(text), out); }
bool Parse(std::string_view text, uint64_t* out) { return absl::SimpleAtoi(View(text), out); }
bool Parse(std::string_view text, int* out) { return absl::SimpleAtoi(View(text), out); }
bool Parse(std::string_view text, bool* out) { return absl::SimpleAtob(View(text), out); }
bool Parse(std::string_view text, std::string* out) {
  *out = std::string(text);
  return true;
}

}  // namespace

absl::Status SetParam(const ParamList& params, std::string_view key, std::string_view value) {
  for (const Param& p : params) {
    if (p.name != key) continue;
    const bool ok = std::visit([&](auto* field) { return Parse(value, field); }, p.field);
    if (!ok)
      return absl::InvalidArgumentError(
          absl::StrCat("param ", View(key), ": bad value '", View(value), "'"));
    return absl::OkStatus();
  }
  return absl::NotFoundError(absl::StrCat("unknown param '", View(key), "'"));
}

std::string ParamNames(const ParamList& params) {
  return absl::StrJoin(params, ", ", [](std::string* out, const Param& p) { out->append(p.name); });
}

}  // namespace percept::sim
