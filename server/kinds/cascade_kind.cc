// The CASCADE kind: object localization of core/localize (cascade paper).
// Training data are labeled laser scans with reflectance and an `instance`
// field (per-point object ids, <= 0 none) and the laser's pose as
// sensor_origin: `percept sim localization` captures, or scans labeled
// alike. The objects are the label-map classes the `classes` parameter
// lists (comma-separated; default: those of chair, kurt, volksbot and
// person that the map has); each keeps the cascade paper's base window
// (localize::DefaultClasses; 20 x 20 for another name). Scans from files or
// clouds carry no object poses, so they add cascade training images only;
// the point models come from `sim_scans` simulated localization scans
// (seeds sim_seed, sim_seed + 1, ...; 3 chairs, 2 kurts, 2 volksbots, 2
// people each, as percept_localize_eval trains), whose ground truth gives
// each object's pose; with sim_fixed_sizes (default 1) the scans' chairs
// and people have one size each (sim fixed_sizes) and each class's point
// model is its first instance's surface (sim::SampleObjectSurface), as
// percept_localize_eval's defaults; 0: random sizes, scan-point models. A request may train from
// simulated scans alone (no clouds, no data_paths; the map is data/label_maps/sim_localization's
// objects). A class without a posed instance is detection-only.
//
// Parameters: classes, sim_scans, sim_seed, sim_fixed_sizes, and the keys of
// core/localize/params.h (training keys, and the detection and matching
// keys stored with the model). The runtime localizes (Localize RPC) and
// labels points: each detection's ray-cast points get its class, the rest
// -1 (what Train's validation scores).
#include <algorithm>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/localize/model_proto.h"
#include "core/localize/params.h"
#include "core/localize/training.h"
#include "core/sim/labels.h"
#include "core/sim/simulate.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

class CascadeRuntime final : public Runtime {
 public:
  explicit CascadeRuntime(localize::LocalizerModel model) : model_(std::move(model)) {}

  const localize::LocalizerModel* localizer() const override { return &model_; }
  bool CanLabel() const override { return true; }

  absl::StatusOr<Labeling> Label(const cloud::PointCloud& cloud,
                                 const CancelToken& cancel) const override {
    auto result = localize::Localize(model_.classes, cloud, model_.options, cancel);
    if (!result.ok()) return result.status();
    Labeling out{
        std::vector<int32_t>(cloud.size(), -1), std::vector<float>(cloud.size(), 0), {}, nullptr};
    for (const localize::Localized& l : result->objects)
      for (int i : l.indices) {
        out.labels[i] = l.label;
        out.confidence[i] = l.localized ? static_cast<float>(l.fitness) : 0.5f;
      }
    return out;
  }

 private:
  const localize::LocalizerModel model_;
};

// The kind's own keys; the rest are core/localize/params.h's.
struct KindKeys {
  std::vector<std::string> classes;  // Empty: the default objects the map has.
  int sim_scans = 0;
  uint64_t sim_seed = 1001;
  bool sim_fixed_sizes = true;
};

absl::Status SplitParameters(const Parameters& parameters, KindKeys* keys,
                             localize::LocalizerTrainOptions* train,
                             localize::LocalizeOptions* localize) {
  localize::OptionMap detect, rest, training;
  localize::SplitOptions(parameters, &detect, &rest);
  for (const auto& [key, value] : rest) {
    if (key == "classes") {
      for (absl::string_view name : absl::StrSplit(value, ',', absl::SkipWhitespace()))
        keys->classes.emplace_back(absl::StripAsciiWhitespace(name));
    } else if (key == "sim_scans") {
      if (!absl::SimpleAtoi(value, &keys->sim_scans) || keys->sim_scans < 0 ||
          keys->sim_scans > 10000)
        return absl::InvalidArgumentError(
            absl::StrCat("sim_scans: '", value, "' is not a count in [0, 10000]"));
    } else if (key == "sim_fixed_sizes") {
      if (value != "0" && value != "1")
        return absl::InvalidArgumentError(
            absl::StrCat("sim_fixed_sizes: '", value, "' is not 0 or 1"));
      keys->sim_fixed_sizes = value == "1";
    } else if (key == "sim_seed") {
      if (!absl::SimpleAtoi(value, &keys->sim_seed))
        return absl::InvalidArgumentError(absl::StrCat("sim_seed: '", value, "' is not a seed"));
    } else {
      training[key] = value;
    }
  }
  if (absl::Status s = localize::SetTrainOptions(training, train); !s.ok())
    return absl::InvalidArgumentError(absl::StrCat(
        s.message(), " (or a detection key, or classes, sim_scans, sim_seed, sim_fixed_sizes)"));
  return localize::SetLocalizeOptions(detect, localize);
}

// The map of simulated scans: the four objects of the localization family.
cloud::LabelMap SimulationMap() {
  auto map = cloud::LabelMap::FromClasses("sim_localization objects",
                                          {{"chair", {sim::labels::localization::kChair}},
                                           {"kurt", {sim::labels::localization::kKurt}},
                                           {"volksbot", {sim::labels::localization::kVolksbot}},
                                           {"person", {sim::labels::localization::kPerson}}});
  return *std::move(map);
}

absl::StatusOr<std::vector<localize::ObjectClass>> Objects(
    const KindKeys& keys, const std::vector<std::string>& class_names) {
  std::vector<std::string> wanted = keys.classes;
  if (wanted.empty())
    for (const auto& c : localize::DefaultClasses())
      if (std::find(class_names.begin(), class_names.end(), c.name) != class_names.end())
        wanted.push_back(c.name);
  if (wanted.empty())
    return absl::InvalidArgumentError(
        "classes: the label map has none of chair, kurt, volksbot, person; name the objects");
  std::vector<localize::ObjectClass> out;
  for (const std::string& name : wanted) {
    auto it = std::find(class_names.begin(), class_names.end(), name);
    if (it == class_names.end())
      return absl::InvalidArgumentError(
          absl::StrCat("classes: '", name, "' is not a class of the label map"));
    localize::ObjectClass c{static_cast<int32_t>(it - class_names.begin()), name, 20, 20};
    for (const auto& d : localize::DefaultClasses())
      if (d.name == name) c.width = d.width, c.height = d.height;
    out.push_back(c);
  }
  return out;
}

absl::StatusOr<localize::TrainingScan> FromLabeled(const cloud::LabeledCloud& item) {
  auto instances = cloud::ReadIntField(item.cloud, "instance");
  if (!instances.ok())
    return absl::InvalidArgumentError(
        absl::StrCat(item.source, ": a CASCADE training scan needs an 'instance' field"));
  return localize::TrainingScan{item.cloud, item.labels, *std::move(instances),
                                {},         {},          item.source};
}

absl::StatusOr<localize::TrainingScan> Simulated(uint64_t seed, bool fixed_sizes,
                                                 const std::vector<std::string>& class_names) {
  sim::SimRequest request;
  request.family = "localization";
  request.sensor = "laser";
  request.seed = seed;
  request.params = {{"chairs", "3"}, {"kurts", "2"}, {"volksbots", "2"}, {"people", "2"}};
  if (fixed_sizes) request.params.push_back({"fixed_sizes", "1"});
  auto simulation = sim::Simulate(request);
  if (!simulation.ok()) return simulation.status();
  const cloud::PointCloud& c = simulation->output.cloud;
  auto raw = cloud::ReadIntField(c, "label");
  auto instances = cloud::ReadIntField(c, "instance");
  if (!raw.ok() || !instances.ok()) return absl::InternalError("simulated scan without labels");
  const cloud::LabelMap map = SimulationMap();
  const auto index = [&](int32_t id) -> int32_t {
    const int32_t k = map.ClassOf(id);
    if (k < 0) return -1;
    auto it = std::find(class_names.begin(), class_names.end(), map.class_names()[k]);
    return it == class_names.end() ? -1 : static_cast<int32_t>(it - class_names.begin());
  };
  localize::TrainingScan scan;
  scan.source = absl::StrCat("simulated scan ", seed);
  for (int32_t id : *raw) scan.labels.push_back(index(id));
  scan.instances = *std::move(instances);
  for (const sim::Object& o : simulation->scene.objects) {
    scan.objects.push_back({o.instance, o.pose, o.box_center, o.box_size});
    if (fixed_sizes)
      scan.surfaces[o.instance] = sim::SampleObjectSurface(simulation->scene, o.instance, 0.005);
  }
  scan.cloud = simulation->output.cloud;
  return scan;
}

class Cascade final : public Kind {
 public:
  v1::ModelKind kind() const override { return v1::CASCADE; }

  absl::Status ValidateParameters(const Parameters& parameters) const override {
    KindKeys keys;
    localize::LocalizerTrainOptions train;
    localize::LocalizeOptions localize;
    return SplitParameters(parameters, &keys, &train, &localize);
  }

  std::optional<cloud::LabelMap> SimulatedLabelMap(const Parameters& parameters) const override {
    KindKeys keys;
    localize::LocalizerTrainOptions train;
    localize::LocalizeOptions localize;
    if (!SplitParameters(parameters, &keys, &train, &localize).ok() || keys.sim_scans == 0)
      return std::nullopt;
    return SimulationMap();
  }

  absl::StatusOr<v1::Model> Train(const std::vector<cloud::LabeledCloud>& data,
                                  const std::vector<std::string>& class_names,
                                  const Parameters& parameters,
                                  const JobContext& job) const override {
    KindKeys keys;
    localize::LocalizerTrainOptions train;
    localize::LocalizerModel model;
    if (auto s = SplitParameters(parameters, &keys, &train, &model.options); !s.ok()) return s;
    auto objects = Objects(keys, class_names);
    if (!objects.ok()) return objects.status();
    std::vector<localize::TrainingScan> scans;
    for (const auto& item : data) {
      auto scan = FromLabeled(item);
      if (!scan.ok()) return scan.status();
      scans.push_back(*std::move(scan));
    }
    for (int k = 0; k < keys.sim_scans; ++k) {
      if (job.cancel.Cancelled()) return absl::CancelledError("cancelled while simulating");
      auto scan = Simulated(keys.sim_seed + k, keys.sim_fixed_sizes, class_names);
      if (!scan.ok()) return scan.status();
      scans.push_back(*std::move(scan));
      job.Report("reading", 0.05 * (k + 1) / keys.sim_scans,
                 absl::StrCat("simulated scan ", keys.sim_seed + k));
    }
    JobContext inner{job.cancel, [&](std::string_view stage, double f, std::string_view m) {
                       job.Report(stage, 0.05 + 0.95 * f, m);
                     }};
    std::vector<localize::ClassTrainReport> report;
    auto trained = localize::TrainLocalizer(scans, *objects, train, inner, &report);
    if (!trained.ok()) return trained.status();
    model.classes = *std::move(trained);
    model.training_scans = static_cast<int>(scans.size());
    Parameters hyper = localize::TrainOptionsMap(train);
    hyper["sim_scans"] = absl::StrCat(keys.sim_scans);
    hyper["sim_seed"] = absl::StrCat(keys.sim_seed);
    hyper["sim_fixed_sizes"] = absl::StrCat(keys.sim_fixed_sizes ? 1 : 0);
    std::string names;
    for (const auto& o : *objects) names += (names.empty() ? "" : ",") + o.name;
    hyper["classes"] = names;
    v1::Model out = NewModel(v1::CASCADE, hyper, class_names);
    if (auto s = localize::ToProto(model, out.mutable_cascade()); !s.ok()) return s;
    auto& stats = *out.mutable_info()->mutable_training_stats();
    stats["training_scans"] = static_cast<double>(scans.size());
    for (const auto& r : report) {
      stats["positives/" + r.name] = r.positives;
      stats["model_points/" + r.name] = r.model_points;
      stats["stages_depth/" + r.name] = static_cast<double>(r.depth.stages.size());
      stats["stages_reflectance/" + r.name] = static_cast<double>(r.reflectance.stages.size());
      stats["seconds_depth/" + r.name] = r.depth.seconds;
      stats["seconds_reflectance/" + r.name] = r.reflectance.seconds;
    }
    return out;
  }

  absl::StatusOr<std::shared_ptr<const Runtime>> Load(const v1::Model& model) const override {
    if (model.params_case() != v1::Model::kCascade)
      return absl::InvalidArgumentError("cascade: a CASCADE model needs cascade parameters");
    auto parsed = localize::FromProto(model.cascade());
    if (!parsed.ok()) return absl::InvalidArgumentError(parsed.status().message());
    const int classes = model.info().class_names_size();
    for (const auto& c : parsed->classes)
      if (c.object.label < 0 || c.object.label >= classes ||
          model.info().class_names(c.object.label) != c.object.name)
        return absl::InvalidArgumentError(
            absl::StrCat("cascade class '", c.object.name, "': label ", c.object.label,
                         " is not that class's index in info.class_names"));
    return std::make_shared<const CascadeRuntime>(*std::move(parsed));
  }
};

}  // namespace

const Kind& CascadeKind() {
  static const Cascade kind;
  return kind;
}

}  // namespace percept::server::kinds
