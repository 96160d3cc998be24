// The BLN kind: the tabletop categorizer of core/tabletop. Training data are
// labeled views whose clouds also carry an `instance` field (per-point
// object ids, <= 0 for none): the categories are the label-map classes of
// the object instances, or the classes the `categories` parameter lists
// (comma-separated; e.g. to leave out a table that the simulator also gives
// an instance id). A runtime categorizes the objects on a table
// (Categorize RPC) and can also label points: each object's points get its
// category where that is a model class, table points the class `table`
// when there is one, the rest -1.
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/tabletop/categorizer.h"
#include "core/tabletop/scoring.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

class BlnRuntime final : public Runtime {
 public:
  BlnRuntime(tabletop::Categorizer categorizer, std::vector<std::string> class_names)
      : categorizer_(std::move(categorizer)), class_names_(std::move(class_names)) {}

  const tabletop::Categorizer* categorizer() const override { return &categorizer_; }
  bool CanLabel() const override { return true; }

  absl::StatusOr<Labeling> Label(const cloud::PointCloud& cloud,
                                 const CancelToken& cancel) const override {
    auto result = categorizer_.Categorize(cloud, {}, cancel);
    if (!result.ok()) return result.status();
    Labeling out{
        std::vector<int32_t>(cloud.size(), -1), std::vector<float>(cloud.size(), 0), {}, nullptr};
    const int table = ClassIndex("table");
    for (uint32_t i : result->segmentation.table_indices) {
      out.labels[i] = table;
      out.confidence[i] = table >= 0 ? 1 : 0;
    }
    for (const auto& object : result->objects) {
      const int label = ClassIndex(categorizer_.classes()[object.category]);
      for (uint32_t i : object.candidate->indices) {
        out.labels[i] = label;
        out.confidence[i] = static_cast<float>(object.confidence);
      }
    }
    return out;
  }

 private:
  int ClassIndex(const std::string& name) const {
    const auto it = std::find(class_names_.begin(), class_names_.end(), name);
    return it == class_names_.end() ? -1 : static_cast<int>(it - class_names_.begin());
  }

  const tabletop::Categorizer categorizer_;
  const std::vector<std::string> class_names_;
};

// The training view of a labeled cloud: categories from the labels of
// instance points; INVALID_ARGUMENT without an `instance` field.
absl::StatusOr<tabletop::TrainingView> MakeView(const cloud::LabeledCloud& item) {
  if (!item.cloud.HasField("instance")) {
    return absl::InvalidArgumentError(absl::StrCat(
        item.source, ": a bln model needs an 'instance' field (per-point object ids)"));
  }
  auto instance = tabletop::ScoringInstances(item.cloud);
  if (!instance.ok()) return instance.status();
  tabletop::TrainingView view;
  view.cloud = &item.cloud;
  view.category = item.labels;
  view.instance = *std::move(instance);
  view.source = item.source;
  return view;
}

constexpr char kCategories[] = "categories";

// The parameters without `categories`, for CategorizerOptions.
Parameters CategorizerParameters(Parameters parameters) {
  parameters.erase(kCategories);
  return parameters;
}

// The `categories` parameter's class names, each checked against the model's.
absl::StatusOr<std::vector<std::string>> ListedCategories(
    const Parameters& parameters, const std::vector<std::string>& class_names) {
  std::vector<std::string> listed;
  const auto it = parameters.find(kCategories);
  if (it == parameters.end()) return listed;
  for (absl::string_view name : absl::StrSplit(it->second, ',', absl::SkipWhitespace())) {
    if (std::find(class_names.begin(), class_names.end(), name) == class_names.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("categories: '", name, "' is not a class of the label map"));
    }
    listed.emplace_back(name);
  }
  if (listed.empty()) return absl::InvalidArgumentError("categories: lists no class");
  return listed;
}

// Category names: the classes that label instance points, in class order.
std::vector<std::string> Categories(const std::vector<tabletop::TrainingView>& views,
                                    const std::vector<std::string>& class_names) {
  std::set<int32_t> seen;
  for (const auto& v : views) {
    for (size_t i = 0; i < v.instance.size(); ++i) {
      if (v.instance[i] >= 0 && v.category[i] >= 0) seen.insert(v.category[i]);
    }
  }
  std::vector<std::string> out;
  for (int32_t k : seen) out.push_back(class_names[k]);
  return out;
}

class Bln final : public Kind {
 public:
  v1::ModelKind kind() const override { return v1::BLN; }

  absl::Status ValidateParameters(const Parameters& parameters) const override {
    return tabletop::CategorizerOptions::FromParameters(CategorizerParameters(parameters)).status();
  }

  absl::StatusOr<v1::Model> Train(const std::vector<cloud::LabeledCloud>& data,
                                  const std::vector<std::string>& class_names,
                                  const Parameters& parameters,
                                  const JobContext& job) const override {
    auto options = tabletop::CategorizerOptions::FromParameters(CategorizerParameters(parameters));
    if (!options.ok()) return options.status();
    auto listed = ListedCategories(parameters, class_names);
    if (!listed.ok()) return listed.status();
    std::vector<tabletop::TrainingView> views;
    for (const auto& item : data) {
      auto view = MakeView(item);
      if (!view.ok()) return view.status();
      views.push_back(*std::move(view));
    }
    // Categories are indices into class_names; remap them to the categories.
    const std::vector<std::string> categories =
        listed->empty() ? Categories(views, class_names) : *listed;
    if (categories.empty())
      return absl::InvalidArgumentError("no labeled point belongs to an object instance");
    for (auto& v : views) {
      for (auto& c : v.category) {
        if (c < 0) continue;
        const auto it = std::find(categories.begin(), categories.end(), class_names[c]);
        c = it == categories.end() ? -1 : static_cast<int32_t>(it - categories.begin());
      }
    }
    auto trained = tabletop::Categorizer::Train(views, categories, tabletop::DefaultDeclarations(),
                                                *options, job);
    if (!trained.ok()) return trained.status();
    v1::Model model;
    v1::ModelInfo* info = model.mutable_info();
    info->set_kind(v1::BLN);
    for (const auto& [key, value] : options->ToParameters()) {
      (*info->mutable_hyper_parameters())[key] = value;
    }
    if (!listed->empty())
      (*info->mutable_hyper_parameters())[kCategories] = absl::StrJoin(*listed, ",");
    for (const auto& name : class_names) info->add_class_names(name);
    trained->ToProto(model.mutable_bln());
    (*info->mutable_training_stats())["training_objects"] = model.bln().training_objects();
    return model;
  }

  absl::StatusOr<std::shared_ptr<const Runtime>> Load(const v1::Model& model) const override {
    if (model.params_case() != v1::Model::kBln)
      return absl::InvalidArgumentError("bln: a BLN model needs bln parameters");
    auto categorizer = tabletop::Categorizer::FromProto(model.bln());
    if (!categorizer.ok()) return categorizer.status();
    const auto& names = model.info().class_names();
    return std::make_shared<const BlnRuntime>(*std::move(categorizer),
                                              std::vector<std::string>(names.begin(), names.end()));
  }
};

}  // namespace

const Kind& BlnKind() {
  static const Bln kind;
  return kind;
}

}  // namespace percept::server::kinds
