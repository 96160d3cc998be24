// percept label, percept eval: labeling clouds through the server.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "clients/cli/classes.h"
#include "clients/cli/commands.h"
#include "clients/cli/render.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/cloud/proto_convert.h"
#include "core/eval/confusion.h"

namespace percept::cli {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A repacked copy of `cloud` without the fields named in `drop`.
cloud::PointCloud DropFields(const cloud::PointCloud& cloud, const std::vector<std::string>& drop) {
  cloud::PointCloud out = cloud;
  out.fields.clear();
  uint32_t step = 0;
  for (const auto& f : cloud.fields) {
    if (std::find(drop.begin(), drop.end(), f.name) != drop.end()) continue;
    out.fields.push_back(f);
    out.fields.back().offset = step;
    step += static_cast<uint32_t>(cloud::SizeOf(f.datatype) * f.count);
  }
  out.point_step = step;
  out.row_step = step * cloud.width;
  out.data.assign(static_cast<size_t>(out.row_step) * cloud.height, 0);
  for (size_t i = 0; i < cloud.size(); ++i) {
    for (size_t k = 0, j = 0; k < cloud.fields.size(); ++k) {
      const auto& f = cloud.fields[k];
      if (std::find(drop.begin(), drop.end(), f.name) != drop.end()) continue;
      const auto& g = out.fields[j++];
      std::memcpy(out.PointData(i) + g.offset, cloud.PointData(i) + f.offset,
                  cloud::SizeOf(f.datatype) * f.count);
    }
  }
  return out;
}

// Labels `cloud` (sent without its label and confidence fields) with `ref`.
grpc::Status LabelCloud(v1::Perception::Stub& stub, const v1::ModelRef& ref,
                        const cloud::PointCloud& cloud, v1::LabelResponse* response) {
  v1::LabelRequest request;
  *request.mutable_model() = ref;
  cloud::ToProto(DropFields(cloud, {"label", "confidence"}),
                 request.mutable_cloud()->mutable_cloud());
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  grpc::Status status = stub.Label(&context, request, response);
  if (status.ok() && static_cast<size_t>(response->labels_size()) != cloud.size()) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        absl::StrCat("the server returned ", response->labels_size(),
                                     " labels for ", cloud.size(), " points"));
  }
  return status;
}

struct LabelOptions {
  std::string model, in, out, png;
};

int Label(const Globals& globals, const LabelOptions& o) {
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  auto cloud = cloud::ReadCloud(o.in);
  if (!cloud.ok()) return Fail(cloud.status());
  auto stub = Connect(globals.server);
  v1::LabelResponse response;
  const auto start = Clock::now();
  const grpc::Status status = LabelCloud(*stub, *ref, *cloud, &response);
  if (!status.ok()) return Fail(status);
  const double seconds = SecondsSince(start);

  render::Classes classes{{response.labels().begin(), response.labels().end()},
                          {response.class_names().begin(), response.class_names().end()}};
  absl::StatusOr<cloud::PointCloud> out = cloud::WithField(
      DropFields(*cloud, {"label", "confidence"}), "label", cloud::DataType::kInt32,
      std::vector<double>(classes.labels.begin(), classes.labels.end()));
  if (out.ok()) {
    out = cloud::WithField(
        *out, "confidence", cloud::DataType::kFloat32,
        std::vector<double>(response.confidence().begin(), response.confidence().end()));
  }
  if (!out.ok()) return Fail(out.status());
  if (absl::Status s = cloud::WritePcd(*out, o.out); !s.ok()) return Fail(s);
  if (absl::Status s = render::WriteClassNames(render::ClassesSidecarPath(o.out), classes.names);
      !s.ok()) {
    return Fail(s);
  }
  std::printf("labeled %zu points of %s with %s:%llu in %.2f s -> %s\n", cloud->size(),
              o.in.c_str(), response.model().name().c_str(),
              static_cast<unsigned long long>(response.model().version()), seconds, o.out.c_str());
  std::vector<size_t> counts(classes.names.size(), 0);
  for (int32_t l : classes.labels) {
    if (l >= 0 && l < static_cast<int32_t>(counts.size())) ++counts[l];
  }
  for (size_t k = 0; k < counts.size(); ++k) {
    std::printf("  %-16s %zu\n", classes.names[k].c_str(), counts[k]);
  }
  if (o.png.empty()) return kOk;
  auto points = cloud::ReadPoints(*cloud);
  if (!points.ok()) return Fail(points.status());
  auto image = render::Render(*points, &classes);
  if (!image.ok()) return Fail(image.status());
  if (absl::Status s = render::WritePng(*image, o.png); !s.ok()) return Fail(s);
  return kOk;
}

struct EvalOptions {
  std::string model;
  std::vector<std::string> data;
  std::string label_map;
  bool json = false;
};

// The label map to score with: --label-map, or the one the model stores.
int EvalLabelMap(v1::Perception::Stub& stub, const v1::ModelRef& ref, const EvalOptions& o,
                 cloud::LabelMap* map) {
  if (!o.label_map.empty()) {
    auto loaded = cloud::LabelMap::Load(o.label_map);
    if (!loaded.ok()) return Fail(loaded.status());
    *map = std::move(*loaded);
    return kOk;
  }
  std::string bytes;
  const grpc::Status status = DownloadModel(stub, ref, &bytes);
  if (!status.ok()) return Fail(status);
  v1::Model model;
  if (!model.ParseFromString(bytes)) {
    return Fail(grpc::Status(grpc::StatusCode::DATA_LOSS, "the exported model does not parse"));
  }
  if (model.label_map().classes().empty()) {
    return UsageError(
        absl::StrCat("model ", FormatModelRef(ref), " stores no label map; pass --label-map"));
  }
  auto converted = cloud::FromProto(model.label_map());
  if (!converted.ok()) return Fail(converted.status(), kRpcError);
  *map = std::move(*converted);
  return kOk;
}

// Truth per point as an index into the model's classes (-1: not scored).
absl::StatusOr<std::vector<int32_t>> Truth(const cloud::PointCloud& cloud, const std::string& path,
                                           const cloud::LabelMap& map,
                                           const std::vector<std::string>& model_classes) {
  if (!cloud.HasField("label")) {
    return absl::InvalidArgumentError(absl::StrCat(path, " has no 'label' field to score against"));
  }
  auto raw = cloud::ReadIntField(cloud, "label");
  if (!raw.ok()) return raw.status();
  std::vector<int32_t> to_model(map.num_classes(), -1);
  for (int k = 0; k < map.num_classes(); ++k) {
    const auto it = std::find(model_classes.begin(), model_classes.end(), map.class_names()[k]);
    if (it == model_classes.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("class '", map.class_names()[k], "' of the label map is not a model class"));
    }
    to_model[k] = static_cast<int32_t>(it - model_classes.begin());
  }
  std::vector<int32_t> truth;
  truth.reserve(raw->size());
  for (int32_t id : *raw) {
    const int32_t k = map.ClassOf(id);
    truth.push_back(k < 0 ? -1 : to_model[k]);
  }
  return truth;
}

int Eval(const Globals& globals, const EvalOptions& o) {
  const auto start = Clock::now();
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  auto stub = Connect(globals.server);
  cloud::LabelMap map;
  if (const int code = EvalLabelMap(*stub, *ref, o, &map); code != kOk) return code;

  std::optional<eval::ConfusionMatrix> matrix;
  v1::ModelInfo model;
  nlohmann::json files = nlohmann::json::array();
  double infer_seconds = 0;
  for (const auto& path : o.data) {
    auto cloud = cloud::ReadCloud(path);
    if (!cloud.ok()) return Fail(cloud.status());
    v1::LabelResponse response;
    const auto label_start = Clock::now();
    const grpc::Status status = LabelCloud(*stub, *ref, *cloud, &response);
    if (!status.ok()) return Fail(status);
    const double label_seconds = SecondsSince(label_start);
    const auto& server_seconds = response.timing().seconds();
    if (const auto it = server_seconds.find("label"); it != server_seconds.end()) {
      infer_seconds += it->second;
    }
    const std::vector<std::string> names(response.class_names().begin(),
                                         response.class_names().end());
    if (!matrix) {
      matrix.emplace(names);
      model = response.model();
    }
    auto truth = Truth(*cloud, path, map, names);
    if (!truth.ok()) return Fail(truth.status());
    eval::ConfusionMatrix file_matrix(names);
    file_matrix.Add(*truth, {response.labels().begin(), response.labels().end()});
    matrix->Merge(file_matrix);
    files.push_back({{"path", path},
                     {"points", cloud->size()},
                     {"scored_points", file_matrix.total()},
                     {"overall_accuracy", file_matrix.OverallAccuracy()},
                     {"label_seconds", label_seconds}});
    if (o.json) {
      std::fprintf(stderr, "%s: %zu points, accuracy %.3f, %.2f s\n", path.c_str(), cloud->size(),
                   file_matrix.OverallAccuracy(), label_seconds);
    }
  }
  nlohmann::json report = matrix->ToJson();
  report["model"] = {
      {"name", model.name()}, {"version", model.version()}, {"kind", KindName(model.kind())}};
  report["label_map"] = map.name();
  report["points"] = matrix->total();
  report["files"] = std::move(files);
  report["seconds"] = {{"total", SecondsSince(start)}, {"infer", infer_seconds}};
  const auto& stats = model.training_stats();
  if (const auto it = stats.find("seconds"); it != stats.end()) {
    report["seconds"]["train"] = it->second;
  }
  if (const auto it = stats.find("reduction_ratio"); it != stats.end()) {
    report["reduction_ratio"] = it->second;
  }
  if (o.json) {
    std::cout << report.dump(2) << std::endl;
    return kOk;
  }
  std::printf("model %s:%llu (%s), %zu files, %lld points scored, %.2f s\n\n", model.name().c_str(),
              static_cast<unsigned long long>(model.version()), KindName(model.kind()).c_str(),
              o.data.size(), static_cast<long long>(matrix->total()),
              report["seconds"]["total"].get<double>());
  std::cout << matrix->ToTable() << "\n";
  for (const auto& f : report["files"]) {
    std::printf("%s: %lld of %lld points scored, accuracy %.3f, %.2f s\n",
                f["path"].get<std::string>().c_str(), f["scored_points"].get<long long>(),
                f["points"].get<long long>(), f["overall_accuracy"].get<double>(),
                f["label_seconds"].get<double>());
  }
  return kOk;
}

}  // namespace

void AddLabelCommand(CLI::App& app, const Globals& globals, Action& action) {
  auto o = std::make_shared<LabelOptions>();
  CLI::App* label = app.add_subcommand("label", "Label a cloud with a stored model");
  label->footer(
      "Writes the input cloud plus 'label' (int32 class index, -1 unlabeled) and 'confidence' "
      "(float32) fields to --out as PCD, the class names beside it in OUT.classes.txt (read by "
      "percept render), and with --png a picture of the labeled cloud.");
  label->add_option("--model", o->model, "NAME or NAME:VERSION (default the latest)")->required();
  label->add_option("--in", o->in, "Cloud file (.pcd, .ply, .xyz_label_conf, .3d)")->required();
  label->add_option("--out", o->out, "Labeled PCD to write")->required();
  label->add_option("--png", o->png, "Also render the labeled cloud to this PNG");
  label->callback(
      [&globals, o, &action] { action = [&globals, o] { return Label(globals, *o); }; });
}

void AddEvalCommand(CLI::App& app, const Globals& globals, Action& action) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* eval = app.add_subcommand("eval", "Score a model on labeled files");
  eval->footer(
      "Each file is labeled by the server and compared with its own raw labels, mapped to "
      "classes by --label-map or else the label map the model was trained with. Prints per-class "
      "precision, recall, F1 and support, overall accuracy, macro F1, the confusion matrix (rows "
      "= truth) and per-file counts; with --json exactly one JSON object on stdout with keys "
      "overall_accuracy, macro_f1, per_class, confusion, class_names, model, label_map, points, "
      "files, seconds {total: this command's wall time, infer: the server's labeling time summed "
      "over the files, train: the model's training time} and, for models trained with a data "
      "reduction (amn), reduction_ratio (training network nodes / labeled training points).");
  // Required unless the tabletop subcommand runs (checked in the callback).
  eval->add_option("--model", o->model, "NAME or NAME:VERSION (default the latest)");
  eval->add_option("--data", o->data, "Labeled cloud files")->expected(1, -1);
  eval->add_option("--label-map", o->label_map, "Label-map file (default: the model's)");
  eval->add_flag("--json", o->json, "Print one JSON object instead of tables");
  AddEvalTabletopCommand(*eval, globals, action);
  AddEvalLocalizeCommand(*eval, globals, action);
  AddEvalCompletionCommand(*eval, globals, action);
  AddEvalRgbdCommand(*eval, action);
  AddEvalKitchenCommand(*eval, action);
  eval->callback([eval, &globals, o, &action] {
    if (eval->got_subcommand("tabletop") || eval->got_subcommand("rgbd") ||
        eval->got_subcommand("localize") || eval->got_subcommand("completion") ||
        eval->got_subcommand("kitchen"))
      return;
    if (o->model.empty() || o->data.empty()) {
      action = [] { return UsageError("eval: --model and --data are required"); };
      return;
    }
    action = [&globals, o] { return Eval(globals, *o); };
  });
}

}  // namespace percept::cli
