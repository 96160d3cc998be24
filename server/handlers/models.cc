#include "server/handlers/handlers.h"

namespace percept::server::handlers {

absl::Status ListModels(const Services& s, const v1::ListModelsRequest& request,
                        v1::ListModelsResponse* response) {
  for (const auto& version : s.store->List(request.all_versions())) {
    *response->add_models() = version->info;
  }
  return absl::OkStatus();
}

absl::Status GetModel(const Services& s, const v1::ModelRef& request, v1::ModelInfo* response,
                      CallScope& call) {
  auto key = ParseModelRef(request, "");
  if (!key.ok()) return key.status();
  call.set_model(key->ToString());
  auto version = s.store->Find(*key);
  if (!version.ok()) return version.status();
  *response = (*version)->info;
  return absl::OkStatus();
}

absl::Status DeleteModel(const Services& s, const v1::DeleteModelRequest& request,
                         v1::DeleteModelResponse* response, CallScope& call) {
  auto key = ParseModelRef(request.model(), "model");
  if (!key.ok()) return key.status();
  call.set_model(key->ToString());
  auto deleted = s.store->Delete(*key);
  if (!deleted.ok()) return deleted.status();
  response->mutable_deleted_versions()->Assign(deleted->begin(), deleted->end());
  return absl::OkStatus();
}

}  // namespace percept::server::handlers
