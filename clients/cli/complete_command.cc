// percept complete: occlusion completion through the server (amn paper,
// section 3), with the meshes written as PLY.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "clients/cli/commands.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/cloud/proto_convert.h"

namespace percept::cli {
namespace {

struct CompleteOptions {
  std::string model, in, out, label_map, classes;
  std::vector<std::string> options;
};

// The request's labels: the model labels the cloud, or the cloud's own
// 'label' field mapped to classes by --label-map.
int SetLabels(const CompleteOptions& o, const cloud::PointCloud& cloud,
              v1::CompleteOcclusionsRequest* request) {
  if (!o.model.empty()) {
    auto ref = ParseModelRef(o.model);
    if (!ref.ok()) return UsageError(ref.status().message());
    *request->mutable_model() = *ref;
    return kOk;
  }
  auto map = cloud::LabelMap::Load(o.label_map);
  if (!map.ok()) return Fail(map.status());
  auto raw = cloud::ReadIntField(cloud, "label");
  if (!raw.ok()) return Fail(raw.status());
  for (int32_t id : *raw) request->add_labels(map->ClassOf(id));
  for (const auto& name : map->class_names()) request->add_class_names(name);
  return kOk;
}

nlohmann::json Report(const v1::CompleteOcclusionsResponse& r) {
  nlohmann::json entities = nlohmann::json::array();
  for (const auto& e : r.entities()) {
    const auto& t = e.prototype_to_entity().position();
    entities.push_back({{"id", e.id()},
                        {"class", r.class_names(e.label())},
                        {"subclass", e.subclass()},
                        {"points", e.point_indices_size()},
                        {"position", {t.x(), t.y(), t.z()}},
                        {"match_error", e.match_error()},
                        {"mesh", absl::StrCat("entity_", e.id(), ".ply")}});
  }
  nlohmann::json prototypes = nlohmann::json::array();
  for (const auto& p : r.prototypes()) {
    prototypes.push_back(
        {{"class", r.class_names(p.label())},
         {"subclass", p.subclass()},
         {"points", p.points().width() * p.points().height()},
         {"triangles", p.mesh().triangles_size() / 3},
         {"entities", std::vector<uint32_t>(p.entity_ids().begin(), p.entity_ids().end())}});
  }
  return {{"entities", entities},
          {"prototypes", prototypes},
          {"seconds", std::map<std::string, double>(r.timing().seconds().begin(),
                                                    r.timing().seconds().end())}};
}

absl::Status WriteMesh(const v1::Mesh& mesh, const std::string& path) {
  cloud::Points vertices;
  for (int i = 0; i + 2 < mesh.vertices_size(); i += 3) {
    vertices.emplace_back(mesh.vertices(i), mesh.vertices(i + 1), mesh.vertices(i + 2));
  }
  std::vector<std::array<uint32_t, 3>> triangles;
  for (int i = 0; i + 2 < mesh.triangles_size(); i += 3) {
    triangles.push_back({mesh.triangles(i), mesh.triangles(i + 1), mesh.triangles(i + 2)});
  }
  return cloud::WritePlyMesh(vertices, triangles, path);
}

int WriteOutputs(const v1::CompleteOcclusionsResponse& r, const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error)
    return Fail(absl::InternalError(absl::StrCat("cannot create ", dir, ": ", error.message())));
  for (int i = 0; i < r.meshes_size(); ++i) {
    if (r.meshes(i).triangles().empty()) continue;
    const std::string path = absl::StrCat(dir, "/entity_", r.entities(i).id(), ".ply");
    if (absl::Status s = WriteMesh(r.meshes(i), path); !s.ok()) return Fail(s);
  }
  auto completed = cloud::FromProto(r.completed());
  if (!completed.ok()) return Fail(completed.status(), kRpcError);
  if (absl::Status s = cloud::WritePcd(*completed, dir + "/completed.pcd"); !s.ok()) return Fail(s);
  std::ofstream(dir + "/report.json") << Report(r).dump(2) << "\n";
  return kOk;
}

int Complete(const Globals& globals, const CompleteOptions& o) {
  if (o.model.empty() == o.label_map.empty()) {
    return UsageError("give --model (the server labels the cloud) or --label-map (its labels)");
  }
  auto cloud = cloud::ReadCloud(o.in);
  if (!cloud.ok()) return Fail(cloud.status());
  v1::CompleteOcclusionsRequest request;
  if (const int code = SetLabels(o, *cloud, &request); code != kOk) return code;
  cloud::ToProto(*cloud, request.mutable_cloud()->mutable_cloud());
  if (!o.classes.empty()) (*request.mutable_options())["classes"] = o.classes;
  for (const auto& option : o.options) {
    const size_t eq = option.find('=');
    if (eq == std::string::npos || eq == 0) {
      return UsageError(absl::StrCat("--option '", option, "' is not KEY=VALUE"));
    }
    (*request.mutable_options())[option.substr(0, eq)] = option.substr(eq + 1);
  }
  auto stub = Connect(globals.server);
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  v1::CompleteOcclusionsResponse response;
  const grpc::Status status = stub->CompleteOcclusions(&context, request, &response);
  if (!status.ok()) return Fail(status);
  if (const int code = WriteOutputs(response, o.out); code != kOk) return code;
  std::printf(
      "%d entities, %d prototypes, %.2f s -> %s (entity_N.ply, completed.pcd, report.json)\n",
      response.entities_size(), response.prototypes_size(), response.timing().seconds().at("total"),
      o.out.c_str());
  for (const auto& p : response.prototypes()) {
    std::printf("  %-12s sub-class %u: %d entities\n", response.class_names(p.label()).c_str(),
                p.subclass(), p.entity_ids_size());
  }
  return kOk;
}

}  // namespace

void AddCompleteCommand(CLI::App& app, const Globals& globals, Action& action) {
  auto o = std::make_shared<CompleteOptions>();
  CLI::App* complete = app.add_subcommand("complete", "Complete occluded objects (amn paper, 3)");
  complete->footer(
      "Splits the labeled points into entities, groups them into sub-classes, matches each onto "
      "its sub-class prototype and writes to --out: entity_N.ply (the prototype mesh at entity "
      "N's pose), completed.pcd (the scene with entities replaced by their prototypes; fields "
      "label, entity) and report.json (entities, sub-classes, poses, fit errors, stage times).");
  complete->add_option("--model", o->model, "Model that labels the cloud (NAME[:VERSION])");
  complete->add_option("--label-map", o->label_map,
                       "Use the cloud's own 'label' field, mapped to classes by this file");
  complete->add_option("--in", o->in, "Cloud file (.pcd, .ply, .xyz_label_conf, .3d)")->required();
  complete->add_option("--out", o->out, "Output folder")->required();
  complete->add_option("--classes", o->classes,
                       "Classes to complete, comma-separated (default all)");
  complete->add_option("--option", o->options, "Completion option KEY=VALUE (repeatable)");
  complete->callback(
      [&globals, o, &action] { action = [&globals, o] { return Complete(globals, *o); }; });
}

}  // namespace percept::cli
