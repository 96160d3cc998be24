// percept map: the semantic map of a kitchen scan by a KITCHEN_CRF model on
// the server (Label RPC), written as DIR/map.json, DIR/map.sdf and
// DIR/meshes/*.ply (core/kitchen/map_export.h).
#include <cstdio>

#include "absl/strings/str_cat.h"
#include "clients/cli/commands.h"
#include "clients/cli/output.h"
#include "core/cloud/io.h"
#include "core/cloud/proto_convert.h"
#include "core/kitchen/map_export.h"

namespace percept::cli {
namespace {

struct MapOptions {
  std::string model, in, out;
};

int Map(const Globals& globals, const MapOptions& o) {
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  auto cloud = cloud::ReadCloud(o.in);
  if (!cloud.ok()) return Fail(cloud.status());
  auto stub = Connect(globals.server);
  v1::LabelRequest request;
  *request.mutable_model() = *ref;
  cloud::ToProto(*cloud, request.mutable_cloud()->mutable_cloud());
  v1::LabelResponse response;
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  const grpc::Status status = stub->Label(&context, request, &response);
  if (!status.ok()) return Fail(status);
  if (response.model().kind() != v1::KITCHEN_CRF) {
    return UsageError(absl::StrCat("map: model ", o.model, " is not a KITCHEN_CRF model"));
  }
  const std::vector<std::string> classes(response.class_names().begin(),
                                         response.class_names().end());
  if (absl::Status s = kitchen::WriteMap(response.semantic_map(), classes, o.out); !s.ok())
    return Fail(s);
  std::printf("%d regions, %d fixtures, %d hinges -> %s/map.json, map.sdf, meshes/\n",
              response.semantic_map().regions_size(), response.semantic_map().fixtures_size(),
              response.semantic_map().hinges_size(), o.out.c_str());
  return kOk;
}

}  // namespace

void AddMapCommand(CLI::App& app, const Globals& globals, Action& action) {
  auto o = std::make_shared<MapOptions>();
  CLI::App* map = app.add_subcommand("map", "Semantic map of a kitchen scan (KITCHEN_CRF model)");
  map->footer(
      "Sends the cloud (metres, Z up) to the server's Label RPC and writes the semantic map: "
      "DIR/map.json (regions with label, plane and box; fixtures; hinges), DIR/map.sdf (a model "
      "Gazebo loads: doors on revolute joints at their hinges, drawers on prismatic joints) and "
      "one PLY mesh per region in DIR/meshes.");
  map->add_option("--model", o->model, "NAME or NAME:VERSION of a KITCHEN_CRF model")->required();
  map->add_option("--in", o->in, "Cloud file (.pcd, .ply, .xyz_label_conf, .3d)")->required();
  map->add_option("--out", o->out, "Folder to write")->required();
  map->callback([&globals, o, &action] { action = [&globals, o] { return Map(globals, *o); }; });
}

}  // namespace percept::cli
