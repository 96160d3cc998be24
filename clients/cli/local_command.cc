// percept render: a local tool, no server (percept sim: sim_command.cc).
#include <cstdio>
#include <memory>
#include <optional>

#include "clients/cli/classes.h"
#include "clients/cli/commands.h"
#include "clients/cli/render.h"
#include "core/cloud/io.h"

namespace percept::cli {
namespace {

struct RenderOptions {
  std::string in, out, label_map;
  render::Options view;
};

int Render(const RenderOptions& o) {
  auto cloud = cloud::ReadCloud(o.in);
  if (!cloud.ok()) return Fail(cloud.status());
  std::optional<cloud::LabelMap> map;
  if (!o.label_map.empty()) {
    auto loaded = cloud::LabelMap::Load(o.label_map);
    if (!loaded.ok()) return Fail(loaded.status());
    map = std::move(*loaded);
  }
  auto classes = render::ResolveClasses(*cloud, o.in, map ? &*map : nullptr);
  if (!classes.ok()) return Fail(classes.status());
  auto points = cloud::ReadPoints(*cloud);
  if (!points.ok()) return Fail(points.status());
  auto image = render::Render(*points, *classes ? &**classes : nullptr, o.view);
  if (!image.ok()) return Fail(image.status());
  if (absl::Status s = render::WritePng(*image, o.out); !s.ok()) return Fail(s);
  std::printf("rendered %zu points (%s) to %s, %dx%d\n", points->size(),
              *classes ? "by class" : "by height", o.out.c_str(), image->cols, image->rows);
  return kOk;
}

}  // namespace

void AddRenderCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* render = app.add_subcommand("render", "Draw a cloud to a PNG (no server)");
  render->footer(
      "An oblique perspective view fitted to the cloud. Coloured by class with a legend when the "
      "cloud has a 'label' field: class indices named by FILE.classes.txt (written by percept "
      "label), or raw ids mapped by --label-map, or else one class per distinct id. Coloured by "
      "height when it has no labels.");
  render->add_option("--in", o->in, "Cloud file (.pcd, .ply, .xyz_label_conf, .3d)")->required();
  render->add_option("--out", o->out, "PNG file to write")->required();
  render->add_option("--label-map", o->label_map, "Label-map file naming (or mapping) the labels");
  render->callback([o, &action] { action = [o] { return Render(*o); }; });
}

}  // namespace percept::cli
