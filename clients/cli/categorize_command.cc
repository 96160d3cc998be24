// percept categorize, percept eval tabletop: tabletop categorization
// through the server (a BLN model, the Categorize RPC).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "clients/cli/commands.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/cloud/proto_convert.h"
#include "core/eval/confusion.h"
#include "core/tabletop/scoring.h"

namespace percept::cli {
namespace {

using Clock = std::chrono::steady_clock;

grpc::Status CategorizeCloud(v1::Perception::Stub& stub, const v1::ModelRef& ref,
                             const cloud::PointCloud& cloud,
                             const std::map<std::string, std::string>& options,
                             v1::CategorizeResponse* response) {
  v1::CategorizeRequest request;
  *request.mutable_model() = ref;
  request.mutable_options()->insert(options.begin(), options.end());
  cloud::ToProto(cloud, request.mutable_cloud()->mutable_cloud());
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  return stub.Categorize(&context, request, response);
}

struct CategorizeOptions {
  std::string model, in;
  std::vector<std::string> options;  // KEY=VALUE segmentation overrides.
  bool json = false;
};

// --option KEY=VALUE pairs as a map; nullopt when one is not KEY=VALUE.
std::optional<std::map<std::string, std::string>> ParseOptions(
    const std::vector<std::string>& pairs) {
  std::map<std::string, std::string> out;
  for (const auto& pair : pairs) {
    const size_t eq = pair.find('=');
    if (eq == std::string::npos || eq == 0) return std::nullopt;
    out[pair.substr(0, eq)] = pair.substr(eq + 1);
  }
  return out;
}

nlohmann::json ObjectJson(const v1::TabletopObject& o) {
  nlohmann::json posterior = nlohmann::json::object();
  for (const auto& p : o.posterior()) posterior[p.category()] = p.probability();
  const auto& c = o.box().center();
  return {
      {"id", o.id()},
      {"category", o.category()},
      {"confidence", o.posterior().empty() ? 0.0 : o.posterior(0).probability()},
      {"points", o.point_indices_size()},
      {"center", {c.x(), c.y(), c.z()}},
      {"posterior", posterior},
      {"evidence", std::map<std::string, std::string>(o.evidence().begin(), o.evidence().end())}};
}

int Categorize(const Globals& globals, const CategorizeOptions& o) {
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  const auto options = ParseOptions(o.options);
  if (!options) return UsageError("--option needs KEY=VALUE");
  auto cloud = cloud::ReadCloud(o.in);
  if (!cloud.ok()) return Fail(cloud.status());
  auto stub = Connect(globals.server);
  v1::CategorizeResponse response;
  if (const grpc::Status s = CategorizeCloud(*stub, *ref, *cloud, *options, &response); !s.ok())
    return Fail(s);
  if (o.json) {
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& object : response.objects()) objects.push_back(ObjectJson(object));
    const auto& n = response.table().normal();
    nlohmann::json out = {
        {"model", {{"name", response.model().name()}, {"version", response.model().version()}}},
        {"table",
         {{"normal", {n.x(), n.y(), n.z()}},
          {"d", response.table().d()},
          {"points", response.table_indices_size()}}},
        {"objects", objects},
        {"seconds", std::map<std::string, double>(response.timing().seconds().begin(),
                                                  response.timing().seconds().end())}};
    std::cout << out.dump(2) << std::endl;
    return kOk;
  }
  std::printf("%s: table %d points, %d objects (model %s:%llu)\n", o.in.c_str(),
              response.table_indices_size(), response.objects_size(),
              response.model().name().c_str(),
              static_cast<unsigned long long>(response.model().version()));
  for (const auto& object : response.objects()) {
    const auto& c = object.box().center();
    std::printf("  object %u: %-12s p=%.2f  %6d points at (%.3f, %.3f, %.3f)\n", object.id(),
                object.category().c_str(),
                object.posterior().empty() ? 0.0 : object.posterior(0).probability(),
                object.point_indices_size(), c.x(), c.y(), c.z());
  }
  return kOk;
}

struct EvalTabletopOptions {
  std::string model, label_map;
  std::vector<std::string> data;
  bool json = false;
};

// The model's BLN categories and label map (unless --label-map names one).
int ModelClasses(v1::Perception::Stub& stub, const v1::ModelRef& ref, const EvalTabletopOptions& o,
                 std::vector<std::string>* classes, std::string* ambiguous, cloud::LabelMap* map) {
  std::string bytes;
  if (const grpc::Status s = DownloadModel(stub, ref, &bytes); !s.ok()) return Fail(s);
  v1::Model model;
  if (!model.ParseFromString(bytes)) {
    return Fail(grpc::Status(grpc::StatusCode::DATA_LOSS, "the exported model does not parse"));
  }
  if (model.params_case() != v1::Model::kBln)
    return UsageError(absl::StrCat("model ", FormatModelRef(ref), " is not a bln model"));
  classes->assign(model.bln().classes().begin(), model.bln().classes().end());
  *ambiguous = model.bln().options().count("ambiguous_class")
                   ? model.bln().options().at("ambiguous_class")
                   : "";
  absl::StatusOr<cloud::LabelMap> loaded = o.label_map.empty() ? cloud::FromProto(model.label_map())
                                                               : cloud::LabelMap::Load(o.label_map);
  if (!loaded.ok()) return Fail(loaded.status());
  if (loaded->num_classes() == 0)
    return UsageError("the model stores no label map; pass --label-map");
  *map = *std::move(loaded);
  return kOk;
}

// Truth of each returned object: the category of the instance it matches
// (IoU >= 0.5), else ambiguous. -1 when the truth is no model class.
absl::StatusOr<std::vector<int32_t>> ObjectTruth(const cloud::PointCloud& cloud,
                                                 const v1::CategorizeResponse& response,
                                                 const cloud::LabelMap& map,
                                                 const std::vector<std::string>& classes,
                                                 const std::string& ambiguous) {
  auto labeled = cloud::ApplyLabelMap(cloud, map);
  if (!labeled.ok()) return labeled.status();
  auto instance = tabletop::ScoringInstances(cloud);
  if (!instance.ok()) return instance.status();
  const auto index = [&](const std::string& name) {
    const auto it = std::find(classes.begin(), classes.end(), name);
    return it == classes.end() ? -1 : static_cast<int32_t>(it - classes.begin());
  };
  std::vector<int32_t> truth;
  for (const auto& object : response.objects()) {
    const std::vector<uint32_t> indices(object.point_indices().begin(),
                                        object.point_indices().end());
    const int32_t id = tabletop::MatchInstance(indices, *instance);
    if (id < 0) {
      truth.push_back(index(ambiguous));
      continue;
    }
    std::map<int32_t, int> votes;
    for (uint32_t i : indices) {
      if ((*instance)[i] == id && labeled->labels[i] >= 0) ++votes[labeled->labels[i]];
    }
    int32_t best = -1, count = 0;
    for (const auto& [k, n] : votes) {
      if (n > count) best = k, count = n;
    }
    truth.push_back(best < 0 ? -1 : index(map.class_names()[best]));
  }
  return truth;
}

int EvalTabletop(const Globals& globals, const EvalTabletopOptions& o) {
  const auto start = Clock::now();
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  auto stub = Connect(globals.server);
  std::vector<std::string> classes;
  std::string ambiguous;
  cloud::LabelMap map;
  if (const int code = ModelClasses(*stub, *ref, o, &classes, &ambiguous, &map); code != kOk)
    return code;
  eval::ConfusionMatrix confusion(classes);
  nlohmann::json files = nlohmann::json::array();
  for (const auto& path : o.data) {
    auto cloud = cloud::ReadCloud(path);
    if (!cloud.ok()) return Fail(cloud.status());
    v1::CategorizeResponse response;
    if (const grpc::Status s = CategorizeCloud(*stub, *ref, *cloud, {}, &response); !s.ok())
      return Fail(s);
    auto truth = ObjectTruth(*cloud, response, map, classes, ambiguous);
    if (!truth.ok())
      return Fail(absl::InvalidArgumentError(absl::StrCat(path, ": ", truth.status().message())));
    for (int k = 0; k < response.objects_size(); ++k) {
      const auto it = std::find(classes.begin(), classes.end(), response.objects(k).category());
      confusion.Add((*truth)[k],
                    it == classes.end() ? -1 : static_cast<int32_t>(it - classes.begin()));
    }
    files.push_back({{"path", path},
                     {"objects", response.objects_size()},
                     {"seconds", response.timing().seconds().count("total")
                                     ? response.timing().seconds().at("total")
                                     : 0.0}});
  }
  nlohmann::json report = tabletop::PaperJson(confusion, ambiguous);
  report["files"] = files;
  report["seconds"] = std::chrono::duration<double>(Clock::now() - start).count();
  if (o.json) {
    std::cout << report.dump(2) << std::endl;
    return kOk;
  }
  std::printf("model %s, %zu files, %lld objects, %.2f s\n\n", FormatModelRef(*ref).c_str(),
              o.data.size(), static_cast<long long>(confusion.total()),
              report["seconds"].get<double>());
  std::cout << tabletop::PaperTable(confusion, ambiguous);
  return kOk;
}

}  // namespace

void AddCategorizeCommand(CLI::App& app, const Globals& globals, Action& action) {
  auto o = std::make_shared<CategorizeOptions>();
  CLI::App* cmd = app.add_subcommand("categorize", "Categorize the objects on a table (bln model)");
  cmd->footer(
      "Sends the cloud (with its amplitude, confidence, rgb and temperature fields when present) "
      "to the Categorize RPC and prints the table and every object with its category and "
      "probability; --json prints one JSON object (table, objects with posterior and evidence, "
      "seconds).");
  cmd->add_option("--model", o->model, "NAME or NAME:VERSION of a bln model")->required();
  cmd->add_option("--in", o->in, "Cloud file (.pcd, .ply)")->required();
  cmd->add_option("--option", o->options,
                  "Segmentation override KEY=VALUE (repeatable): up, plane_distance, near_height, "
                  "cluster_tolerance, min_cluster_points, min_component_points, use_amplitude, "
                  "range_compensated_amplitude, flying_pixel_jump, low_confidence_share, "
                  "low_confidence_depth, amplitude_components, low_confidence_ray_height, "
                  "component_smooth_deg");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback(
      [&globals, o, &action] { action = [&globals, o] { return Categorize(globals, *o); }; });
}

void AddEvalTabletopCommand(CLI::App& eval, const Globals& globals, Action& action) {
  auto o = std::make_shared<EvalTabletopOptions>();
  CLI::App* cmd = eval.add_subcommand("tabletop", "Score a bln model's categorization");
  cmd->footer(
      "Each file (with 'label' and 'instance' fields, e.g. from percept sim tabletop) is "
      "categorized by the server; an object's truth is the class of the instance it overlaps "
      "with IoU >= 0.5, or ambiguous. Prints the paper's Table I layout (correct, number, ratio "
      "per class; overall; objects without ambiguous) and the confusion matrix (rows = truth); "
      "--json: one JSON object with the keys of percept eval plus objects_accuracy.");
  cmd->add_option("--model", o->model, "NAME or NAME:VERSION of a bln model")->required();
  cmd->add_option("--data", o->data, "Labeled cloud files")->required()->expected(1, -1);
  cmd->add_option("--label-map", o->label_map, "Label-map file (default: the model's)");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback(
      [&globals, o, &action] { action = [&globals, o] { return EvalTabletop(globals, *o); }; });
}

}  // namespace percept::cli
