#include "core/amn/amn.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

void SetTrainingStats(const amn::TrainingStats& stats, v1::ModelInfo* info) {
  auto& out = *info->mutable_training_stats();
  out["input_points"] = static_cast<double>(stats.input_points);
  out["network_nodes"] = static_cast<double>(stats.network_nodes);
  out["network_edges"] = static_cast<double>(stats.network_edges);
  out["reduction_ratio"] = stats.reduction_ratio;
  out["oracle_rounds"] = stats.oracle_rounds;
  out["objective"] = stats.objective;
}

class Amn final : public Kind {
 public:
  v1::ModelKind kind() const override { return v1::AMN; }

  absl::Status ValidateParameters(const Parameters& parameters) const override {
    auto options = amn::Options::FromParameters(parameters);
    if (!options.ok()) return options.status();
    return options->Validate();
  }

  absl::StatusOr<v1::Model> Train(const std::vector<cloud::LabeledCloud>& data,
                                  const std::vector<std::string>& class_names,
                                  const Parameters& parameters,
                                  const JobContext& job) const override {
    auto options = amn::Options::FromParameters(parameters);
    if (!options.ok()) return options.status();
    auto trained = amn::Train(data, class_names, *options, job);
    if (!trained.ok()) return trained.status();
    v1::Model model = NewModel(v1::AMN, options->ToParameters(), class_names);
    SetTrainingStats(trained->training(), model.mutable_info());
    trained->ToProto(model.mutable_amn());
    return model;
  }

  absl::StatusOr<std::shared_ptr<const Runtime>> Load(const v1::Model& model) const override {
    if (model.params_case() != v1::Model::kAmn) {
      return absl::InvalidArgumentError("amn: an AMN model needs amn parameters");
    }
    const auto& names = model.info().class_names();
    if (names.size() < 2) {
      return absl::InvalidArgumentError("info.class_names: an AMN model needs two classes or more");
    }
    auto parsed = amn::Model::FromProto(model.amn(), {names.begin(), names.end()});
    if (!parsed.ok()) return absl::InvalidArgumentError(parsed.status().message());
    return std::make_shared<const LabelingRuntime<amn::Model>>(*std::move(parsed));
  }
};

}  // namespace

const Kind& AmnKind() {
  static const Amn kind;
  return kind;
}

}  // namespace percept::server::kinds
