#include "core/pointwise/pointwise.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

class Pointwise final : public Kind {
 public:
  v1::ModelKind kind() const override { return v1::POINTWISE; }

  absl::Status ValidateParameters(const Parameters& parameters) const override {
    auto options = pointwise::Options::FromParameters(parameters);
    if (!options.ok()) return options.status();
    return options->Validate();
  }

  absl::StatusOr<v1::Model> Train(const std::vector<cloud::LabeledCloud>& data,
                                  const std::vector<std::string>& class_names,
                                  const Parameters& parameters,
                                  const JobContext& job) const override {
    auto options = pointwise::Options::FromParameters(parameters);
    if (!options.ok()) return options.status();
    auto trained = pointwise::Train(data, class_names, *options, job);
    if (!trained.ok()) return trained.status();
    v1::Model model = NewModel(v1::POINTWISE, options->ToParameters(), class_names);
    trained->ToProto(model.mutable_pointwise());
    return model;
  }

  absl::StatusOr<std::shared_ptr<const Runtime>> Load(const v1::Model& model) const override {
    if (model.params_case() != v1::Model::kPointwise) {
      return absl::InvalidArgumentError("pointwise: a POINTWISE model needs pointwise parameters");
    }
    const auto& names = model.info().class_names();
    if (names.empty())
      return absl::InvalidArgumentError("info.class_names: the model has no classes");
    auto parsed = pointwise::Model::FromProto(model.pointwise(), {names.begin(), names.end()});
    if (!parsed.ok()) return absl::InvalidArgumentError(parsed.status().message());
    return std::make_shared<const LabelingRuntime<pointwise::Model>>(*std::move(parsed));
  }
};

}  // namespace

const Kind& PointwiseKind() {
  static const Pointwise kind;
  return kind;
}

}  // namespace percept::server::kinds
