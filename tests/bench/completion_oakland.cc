// percept_completion_oakland: the smoke test of occlusion completion on a
// real scan (amn paper, section 4 ran on a real facade): one VMR-Oakland
// file, its own labels mapped by data/label_maps/oakland5.txt, completed
// for the classes given (default facade,pole). Writes DIR/report.json
// (entities and sub-classes per class, stage times) and DIR/completed.png:
// the scan as labeled (top) over the completed scene (bottom: the kept
// points and every entity's placed prototype mesh, sampled), both drawn by
// clients/cli's renderer with class colours.
//
//   percept_completion_oakland FILE DIR [CLASSES] [KEY=VALUE]...
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "absl/strings/str_split.h"
#include "clients/cli/render.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/completion/completion.h"

namespace {

using namespace percept;

[[noreturn]] void Fail(const std::string& message) {
  std::cerr << "percept_completion_oakland: " << message << "\n";
  std::exit(2);
}

template <typename T>
T Check(absl::StatusOr<T> value) {
  if (!value.ok()) Fail(std::string(value.status().message()));
  return *std::move(value);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) Fail("usage: percept_completion_oakland FILE DIR [CLASSES] [KEY=VALUE]...");
  const std::string file = argv[1], dir = argv[2];
  const std::string class_list = argc > 3 ? argv[3] : "facade,pole";
  std::map<std::string, std::string> params;
  for (int i = 4; i < argc; ++i) {
    const std::string kv = argv[i];
    const size_t eq = kv.find('=');
    if (eq == std::string::npos) Fail("not KEY=VALUE: " + kv);
    params[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  const auto map = Check(
      cloud::LabelMap::Load(std::string(PERCEPT_SOURCE_DIR) + "/data/label_maps/oakland5.txt"));
  const auto& names = map.class_names();
  const cloud::LabeledCloud scan =
      Check(cloud::ApplyLabelMap(Check(cloud::ReadOakland(file)), map, file));
  const cloud::Points points = Check(cloud::ReadPoints(scan.cloud));
  std::vector<int32_t> classes;
  for (absl::string_view name : absl::StrSplit(class_list, ',', absl::SkipEmpty())) {
    const auto it = std::find(names.begin(), names.end(), std::string(name));
    if (it == names.end()) Fail("unknown class " + std::string(name));
    classes.push_back(static_cast<int32_t>(it - names.begin()));
  }
  const auto start = std::chrono::steady_clock::now();
  const completion::Result result = Check(completion::Complete(
      points, scan.labels, classes, Check(completion::Options::FromParameters(params))));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // The completed scene: kept points, then each placed mesh sampled.
  cloud::Points scene;
  std::vector<int32_t> scene_labels;
  for (size_t i = 0; i < result.points.size(); ++i) {
    if (result.entity[i] >= 0) continue;
    scene.push_back(result.points[i]);
    scene_labels.push_back(result.labels[i]);
  }
  nlohmann::json prototypes = nlohmann::json::array();
  for (const auto& p : result.prototypes) {
    prototypes.push_back({{"class", names[p.label]},
                          {"subclass", p.subclass},
                          {"entities", p.entities.size()},
                          {"points", p.points.size()},
                          {"triangles", p.mesh.triangles.size()}});
  }
  for (const auto& e : result.entities) {
    for (const auto& p : result.meshes[e.id].Sample(400, 7)) {
      scene.push_back(p);
      scene_labels.push_back(e.label);
    }
  }
  std::filesystem::create_directories(dir);
  render::Options view;
  view.width = 1200;
  view.legend = true;
  const render::Classes before{scan.labels, names}, after{scene_labels, names};
  const cv::Mat top = Check(render::Render(points, &before, view));
  cv::Mat bottom = Check(render::Render(scene, &after, view));
  if (bottom.cols != top.cols) Fail("panels differ in width");
  cv::Mat picture;
  cv::vconcat(top, bottom, picture);
  if (auto s = render::WritePng(picture, dir + "/completed.png"); !s.ok())
    Fail(std::string(s.message()));
  nlohmann::json report = {{"file", std::filesystem::path(file).filename().string()},
                           {"points", points.size()},
                           {"classes", class_list},
                           {"entities", result.entities.size()},
                           {"prototypes", prototypes},
                           {"seconds", seconds},
                           {"stages", result.seconds}};
  std::ofstream(dir + "/report.json") << report.dump(2) << "\n";
  std::cout << report.dump(2) << "\n";
  return 0;
}
