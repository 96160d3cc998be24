// The KITCHEN_CRF kind: the semantic map of core/kitchen (kitchen CRF
// paper). Training data are labeled registered scans (Z up) whose class
// names are the map's (floor, table, ceiling, wall, cupboard, drawer,
// appliance, side, handle, knob; data/label_maps/sim_kitchen.txt gives
// them); other names are ignored. The model's classes are the map's. Label
// returns per-point labels (region classes, handle and knob points; -1
// elsewhere, and on vertical regions when the scan has no floor or ceiling)
// and the semantic map (regions, fixtures, hinges, meshes).
#include <algorithm>

#include "absl/strings/str_cat.h"
#include "core/kitchen/map_export.h"
#include "core/kitchen/semantic_map.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

class KitchenRuntime final : public Runtime {
 public:
  explicit KitchenRuntime(kitchen::KitchenModel model) : model_(std::move(model)) {}
  bool CanLabel() const override { return true; }

  absl::StatusOr<Labeling> Label(const cloud::PointCloud& cloud,
                                 const CancelToken& cancel) const override {
    auto points = cloud::ReadPoints(cloud);
    if (!points.ok()) return points.status();
    auto map = kitchen::BuildMap(model_, *points, cancel);
    if (!map.ok()) return map.status();
    Labeling out{map->point_labels, map->point_confidence, {}, nullptr};
    auto proto = std::make_shared<v1::SemanticMap>();
    kitchen::ToProto(*map, *points, proto.get());
    out.semantic_map = std::move(proto);
    return out;
  }

 private:
  const kitchen::KitchenModel model_;
};

class Kitchen final : public Kind {
 public:
  v1::ModelKind kind() const override { return v1::KITCHEN_CRF; }

  absl::Status ValidateParameters(const Parameters& parameters) const override {
    return kitchen::MapOptions::FromParameters(parameters).status();
  }

  absl::StatusOr<v1::Model> Train(const std::vector<cloud::LabeledCloud>& data,
                                  const std::vector<std::string>& class_names,
                                  const Parameters& parameters,
                                  const JobContext& job) const override {
    auto options = kitchen::MapOptions::FromParameters(parameters);
    if (!options.ok()) return options.status();
    std::vector<int32_t> to_map(class_names.size());
    for (size_t k = 0; k < class_names.size(); ++k)
      to_map[k] = kitchen::MapClassIndex(class_names[k]);
    std::vector<kitchen::TrainingScan> scans;
    for (const auto& item : data) {
      auto points = cloud::ReadPoints(item.cloud);
      if (!points.ok()) return points.status();
      kitchen::TrainingScan scan{*std::move(points), {}, item.source};
      scan.classes.reserve(item.labels.size());
      for (int32_t l : item.labels) {
        scan.classes.push_back(l >= 0 && l < static_cast<int32_t>(to_map.size()) ? to_map[l] : -1);
      }
      scans.push_back(std::move(scan));
    }
    auto trained = kitchen::TrainModel(scans, *options, job);
    if (!trained.ok()) return trained.status();
    v1::Model model = NewModel(v1::KITCHEN_CRF, options->ToParameters(), kitchen::MapClasses());
    trained->ToProto(model.mutable_kitchen_crf());
    (*model.mutable_info()->mutable_training_stats())["training_regions"] =
        trained->training_regions;
    return model;
  }

  absl::StatusOr<std::shared_ptr<const Runtime>> Load(const v1::Model& model) const override {
    if (model.params_case() != v1::Model::kKitchenCrf)
      return absl::InvalidArgumentError(
          "kitchen crf: a KITCHEN_CRF model needs kitchen_crf parameters");
    const auto& names = model.info().class_names();
    if (!std::equal(names.begin(), names.end(), kitchen::MapClasses().begin(),
                    kitchen::MapClasses().end()))
      return absl::InvalidArgumentError(
          "info.class_names: a KITCHEN_CRF model's classes are the map's (floor, table, ceiling, "
          "wall, cupboard, drawer, appliance, side, handle, knob)");
    auto parsed = kitchen::KitchenModel::FromProto(model.kitchen_crf());
    if (!parsed.ok()) return absl::InvalidArgumentError(parsed.status().message());
    return std::make_shared<const KitchenRuntime>(*std::move(parsed));
  }
};

}  // namespace

const Kind& KitchenKind() {
  static const Kitchen kind;
  return kind;
}

}  // namespace percept::server::kinds
