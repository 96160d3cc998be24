#include <algorithm>
#include <initializer_list>

#include "absl/strings/str_cat.h"
#include "server/handlers/handlers.h"
#include "server/kinds/kind.h"

namespace percept::server::handlers {
namespace {

// Checks what every perception request carries, then answers UNIMPLEMENTED.
// A request naming an existing model of a kind the RPC cannot use gets
// FAILED_PRECONDITION, the answer it will keep once the method lands.
absl::Status NotYet(const Services& s, absl::string_view rpc, v1::ModelKind needed,
                    std::initializer_list<v1::ModelKind> accepted, const v1::ModelRef& model,
                    bool model_required, const v1::CloudSource& source, CallScope& call,
                    absl::StatusOr<cloud::PointCloud>* cloud = nullptr) {
  if (model_required || !model.name().empty()) {
    auto key = ParseModelRef(model, "model");
    if (!key.ok()) return key.status();
    call.set_model(key->ToString());
    if (auto found = s.store->Find(*key); found.ok()) {
      const v1::ModelInfo& info = (*found)->info;
      if (info.state() == v1::ModelInfo::READY &&
          std::find(accepted.begin(), accepted.end(), info.kind()) == accepted.end()) {
        return absl::FailedPreconditionError(
            absl::StrCat(rpc, ": model '", info.name(), ":", info.version(), "' is of kind ",
                         kinds::KindName(info.kind()), "; ", rpc, " needs a ",
                         kinds::KindName(needed), " model"));
      }
    }
  }
  absl::StatusOr<cloud::PointCloud> decoded = ReadCloudSource(s, source, "cloud");
  if (!decoded.ok()) return decoded.status();
  if (cloud != nullptr) *cloud = std::move(decoded);
  return absl::UnimplementedError(
      absl::StrCat(rpc, ": model kind ", kinds::KindName(needed), " is not implemented yet"));
}

}  // namespace

absl::Status Localize(const Services& s, const v1::LocalizeRequest& request, CallScope& call) {
  return NotYet(s, "Localize", v1::CASCADE, {v1::CASCADE}, request.model(), true, request.cloud(),
                call);
}

}  // namespace percept::server::handlers
