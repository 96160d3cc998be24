// percept complete: occlusion completion through the server (amn paper,
// section 3), with the meshes written as PLY.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include <Eigen/Geometry>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "clients/cli/commands.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/cloud/proto_convert.h"
#include "core/eval/adjusted_rand.h"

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

// The request for `cloud` (labels, classes, options); kOk or an exit code.
int BuildRequest(const CompleteOptions& o, const cloud::PointCloud& cloud,
                 v1::CompleteOcclusionsRequest& request) {
  if (const int code = SetLabels(o, cloud, &request); code != kOk) return code;
  cloud::ToProto(cloud, request.mutable_cloud()->mutable_cloud());
  if (!o.classes.empty()) (*request.mutable_options())["classes"] = o.classes;
  for (const auto& option : o.options) {
    const size_t eq = option.find('=');
    if (eq == std::string::npos || eq == 0) {
      return UsageError(absl::StrCat("--option '", option, "' is not KEY=VALUE"));
    }
    (*request.mutable_options())[option.substr(0, eq)] = option.substr(eq + 1);
  }
  return kOk;
}

int Complete(const Globals& globals, const CompleteOptions& o) {
  if (o.model.empty() == o.label_map.empty()) {
    return UsageError("give --model (the server labels the cloud) or --label-map (its labels)");
  }
  auto cloud = cloud::ReadCloud(o.in);
  if (!cloud.ok()) return Fail(cloud.status());
  v1::CompleteOcclusionsRequest request;
  if (const int code = BuildRequest(o, *cloud, request); code != kOk) return code;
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

// percept eval completion: captures of `percept sim facade` (cloud.pcd with
// the instance field, ground_truth.json with the objects) completed by the
// server and scored against their ground truth.
struct EvalCompletionOptions {
  CompleteOptions complete;
  std::vector<std::string> data;
  std::string kind_class = "window";
  bool json = false;
};

struct TrueObject {
  std::string kind;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // World <- box (centre).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

absl::StatusOr<std::map<int32_t, TrueObject>> ReadObjects(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("objects"))
    return absl::InvalidArgumentError(absl::StrCat(path, ": no objects"));
  std::map<int32_t, TrueObject> out;
  for (const auto& o : j["objects"]) {
    TrueObject t;
    t.kind = o.value("kind", "");
    // The box: its centre in the world, its size along the object's axes.
    const auto& box = o["box"];
    const auto& q = box["quaternion"];
    t.pose.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
    t.pose.translation() = Eigen::Vector3d(box["center"][0], box["center"][1], box["center"][2]);
    t.size = Eigen::Vector3d(box["size"][0], box["size"][1], box["size"][2]);
    out[o["instance"].get<int32_t>()] = t;
  }
  return out;
}

// Share of `mesh`'s vertices inside `object`'s box grown by `margin`.
double ShareInside(const v1::Mesh& mesh, const TrueObject& object, double margin) {
  const int n = mesh.vertices_size() / 3;
  if (n == 0) return 0;
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v(mesh.vertices(3 * i), mesh.vertices(3 * i + 1),
                            mesh.vertices(3 * i + 2));
    const Eigen::Vector3d local = object.pose.inverse() * v;
    if ((local.cwiseAbs().array() <= (object.size / 2).array() + margin).all()) ++inside;
  }
  return static_cast<double>(inside) / n;
}

int EvalCompletion(const Globals& globals, const EvalCompletionOptions& o) {
  if (o.complete.model.empty() == o.complete.label_map.empty()) {
    return UsageError("give --model (the server labels the clouds) or --label-map (their labels)");
  }
  auto stub = Connect(globals.server);
  std::vector<int> true_kinds, subclasses;
  std::map<std::string, int> kind_ids;
  nlohmann::json captures = nlohmann::json::array();
  double inside_sum = 0, purity_sum = 0;
  int scored = 0;
  for (size_t c = 0; c < o.data.size(); ++c) {
    const std::filesystem::path dir = std::filesystem::is_directory(o.data[c])
                                          ? std::filesystem::path(o.data[c])
                                          : std::filesystem::path(o.data[c]).parent_path();
    auto cloud = cloud::ReadCloud((dir / "cloud.pcd").string());
    if (!cloud.ok()) return Fail(cloud.status());
    auto instance = cloud::ReadIntField(*cloud, "instance");
    if (!instance.ok()) return Fail(instance.status());
    auto objects = ReadObjects((dir / "ground_truth.json").string());
    if (!objects.ok()) return Fail(objects.status());
    v1::CompleteOcclusionsRequest request;
    if (const int code = BuildRequest(o.complete, *cloud, request); code != kOk) return code;
    grpc::ClientContext context;
    SetDeadline(context, kWorkDeadline);
    v1::CompleteOcclusionsResponse r;
    const grpc::Status status = stub->CompleteOcclusions(&context, request, &r);
    if (!status.ok()) return Fail(status);
    nlohmann::json entities = nlohmann::json::array();
    for (int i = 0; i < r.entities_size(); ++i) {
      const auto& e = r.entities(i);
      if (r.class_names(e.label()) != o.kind_class || e.point_indices().empty()) continue;
      std::map<int32_t, int> votes;
      for (uint32_t p : e.point_indices()) ++votes[(*instance)[p]];
      auto top = votes.begin();
      for (auto it = votes.begin(); it != votes.end(); ++it) {
        if (it->second > top->second) top = it;
      }
      const auto object = objects->find(top->first);
      if (object == objects->end()) continue;
      // Sub-classes are found per capture: the kinds are keyed per capture too.
      const std::string key = absl::StrCat(c, "/", object->second.kind);
      kind_ids.emplace(key, static_cast<int>(kind_ids.size()));
      true_kinds.push_back(kind_ids[key]);
      subclasses.push_back(static_cast<int>(c) * 100000 + static_cast<int>(e.subclass()));
      const double purity = static_cast<double>(top->second) / e.point_indices_size();
      const double inside = ShareInside(r.meshes(i), object->second, 0.03);
      inside_sum += inside, purity_sum += purity, ++scored;
      entities.push_back({{"id", e.id()},
                          {"instance", top->first},
                          {"kind", object->second.kind},
                          {"subclass", e.subclass()},
                          {"purity", purity},
                          {"mesh_inside_box", inside}});
    }
    captures.push_back({{"data", dir.string()},
                        {"entities", entities},
                        {"seconds", r.timing().seconds().at("total")}});
  }
  const double ari = eval::AdjustedRandIndex(true_kinds, subclasses).value_or(0.0);
  const nlohmann::json out = {{"class", o.kind_class},
                              {"entities_scored", scored},
                              {"subclass_adjusted_rand", ari},
                              {"mean_purity", scored ? purity_sum / scored : 0.0},
                              {"mean_mesh_inside_box", scored ? inside_sum / scored : 0.0},
                              {"captures", captures}};
  if (o.json) {
    std::printf("%s\n", out.dump(2).c_str());
    return kOk;
  }
  std::printf("%s entities scored: %d in %zu captures\n", o.kind_class.c_str(), scored,
              o.data.size());
  std::printf("  sub-classes vs true kinds: adjusted Rand index %.3f\n", ari);
  std::printf("  entity purity (share of its points on its object): %.3f\n",
              out["mean_purity"].get<double>());
  std::printf("  placed meshes inside the true object box (+3 cm): %.3f\n",
              out["mean_mesh_inside_box"].get<double>());
  return kOk;
}

}  // namespace

void AddEvalCompletionCommand(CLI::App& eval, const Globals& globals, Action& action) {
  auto o = std::make_shared<EvalCompletionOptions>();
  CLI::App* cmd = eval.add_subcommand("completion", "Score occlusion completion (amn paper, 3-4)");
  cmd->footer(
      "Each --data item is a capture folder of `percept sim facade --sensor laser` (cloud.pcd "
      "with label and instance fields, ground_truth.json) or its cloud.pcd. The server labels "
      "(--model) or takes the labels (--label-map) and completes each cloud; every entity of "
      "--class (default window) is matched to the object most of its points belong to. Reports "
      "the adjusted Rand index of the sub-classes against the objects' true kinds (per capture), "
      "the entities' purity and the share of each placed prototype mesh inside its object's "
      "true box grown by 3 cm. The surface scores (share of the true surface within 3 cm of the "
      "mesh and back, Chamfer, the interpolation baseline) need a second scan without the "
      "occluders and the scene meshes: tests/bench percept_completion_eval. --json: one JSON "
      "object.");
  cmd->add_option("--model", o->complete.model, "Model that labels the clouds (NAME[:VERSION])");
  cmd->add_option("--label-map", o->complete.label_map,
                  "Use the clouds' own 'label' field, mapped to classes by this file");
  cmd->add_option("--data", o->data, "Capture folders or their cloud.pcd")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--classes", o->complete.classes,
                  "Classes to complete, comma-separated (default all)");
  cmd->add_option("--class", o->kind_class, "Class whose sub-classes are scored (default window)");
  cmd->add_option("--option", o->complete.options, "Completion option KEY=VALUE (repeatable)");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback(
      [&globals, o, &action] { action = [&globals, o] { return EvalCompletion(globals, *o); }; });
}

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
