#include "server/kinds/kind.h"

#include "absl/strings/str_cat.h"
#include "server/base/status.h"

namespace percept::server::kinds {

absl::StatusOr<Labeling> Runtime::Label(const cloud::PointCloud&, const CancelToken&) const {
  return absl::FailedPreconditionError("this model kind cannot label points");
}

v1::Model NewModel(v1::ModelKind kind, const Parameters& hyper_parameters,
                   const std::vector<std::string>& class_names) {
  v1::Model model;
  v1::ModelInfo* info = model.mutable_info();
  info->set_kind(kind);
  info->mutable_hyper_parameters()->insert(hyper_parameters.begin(), hyper_parameters.end());
  for (const auto& name : class_names) info->add_class_names(name);
  return model;
}

std::string KindName(v1::ModelKind kind) {
  if (!v1::ModelKind_IsValid(kind)) return absl::StrCat("KIND_", static_cast<int>(kind));
  return v1::ModelKind_Name(kind);
}

absl::StatusOr<const Kind*> FindKind(v1::ModelKind kind, absl::string_view field) {
  if (kind == v1::MODEL_KIND_UNSPECIFIED) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": the model kind is required"));
  }
  if (!v1::ModelKind_IsValid(kind)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": unknown model kind ", static_cast<int>(kind)));
  }
  switch (kind) {
    case v1::POINTWISE:
      return &PointwiseKind();
    case v1::AMN:
      return &AmnKind();
    case v1::BLN:
      return &BlnKind();
    case v1::RGBD_MRF:
      return &RgbdMrfKind();
    case v1::GEOMETRIC:
      return &GeometricKind();
    case v1::KITCHEN_CRF:
      return &KitchenKind();
    case v1::CASCADE:
      return &CascadeKind();
    default:
      return absl::UnimplementedError(
          absl::StrCat("model kind ", KindName(kind), " is not implemented yet"));
  }
}

absl::StatusOr<std::shared_ptr<const Runtime>> LoadRuntime(const v1::Model& model) {
  auto kind = FindKind(model.info().kind(), "info.kind");
  if (!kind.ok()) return kind.status();
  absl::StatusOr<std::shared_ptr<const Runtime>> runtime;
  auto status = CatchExceptions("loading the model", [&] {
    runtime = (*kind)->Load(model);
    return runtime.status();
  });
  if (!status.ok()) return status;
  return runtime;
}

}  // namespace percept::server::kinds
