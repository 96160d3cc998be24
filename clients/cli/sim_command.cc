// percept sim: synthetic labeled scenes, no server. `sim demo` writes the
// quick start's demo street; `sim FAMILY` captures a scene of the library
// (core/sim/scenes.h) with a virtual sensor into a folder (core/sim/simulate.h).
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "clients/cli/commands.h"
#include "core/cloud/io.h"
#include "core/sim/demo_scene.h"
#include "core/sim/scenes.h"
#include "core/sim/simulate.h"

namespace percept::cli {
namespace {

struct DemoOptions {
  uint64_t seed = 1;
  std::string out;
};

int SimDemo(const DemoOptions& o) {
  sim::DemoSceneOptions options;
  options.seed = o.seed;
  const cloud::PointCloud scene = sim::MakeDemoStreet(options);
  if (absl::Status s = cloud::WritePcd(scene, o.out); !s.ok()) return Fail(s);
  std::printf("wrote the synthetic demo street (seed %llu, %zu points) to %s\n",
              static_cast<unsigned long long>(o.seed), scene.size(), o.out.c_str());
  return kOk;
}

struct CaptureOptions {
  std::string family, sensor, out;
  uint64_t seed = 1;
  std::vector<std::string> params;
};

int SimCapture(const CaptureOptions& o) {
  sim::SimRequest request{o.family, o.sensor, o.seed, {}};
  for (const std::string& p : o.params) {
    const size_t eq = p.find('=');
    if (eq == std::string::npos || eq == 0)
      return UsageError("--param wants KEY=VALUE, got '" + p + "'");
    request.params.emplace_back(p.substr(0, eq), p.substr(eq + 1));
  }
  const auto start = std::chrono::steady_clock::now();
  auto simulation = sim::Simulate(request);
  if (!simulation.ok()) {
    return absl::IsInvalidArgument(simulation.status()) || absl::IsNotFound(simulation.status())
               ? UsageError(std::string(simulation.status().message()))
               : Fail(simulation.status());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (absl::Status s = sim::WriteCapture(*simulation, o.seed, o.out); !s.ok()) return Fail(s);
  const sim::SensorOutput& out = simulation->output;
  std::printf(
      "%s seed %llu, %s: %zu points (%ux%u), %zu objects, %zu images, %llu rays in %.3f s -> %s\n",
      o.family.c_str(), static_cast<unsigned long long>(o.seed), out.sensor.c_str(),
      out.cloud.size(), out.cloud.width, out.cloud.height, simulation->scene.objects.size(),
      out.images.size(), static_cast<unsigned long long>(out.rays), seconds, o.out.c_str());
  return kOk;
}

void AddDemo(CLI::App& sim, Action& action) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* demo = sim.add_subcommand("demo", "Write the synthetic demo street as PCD");
  demo->footer(
      "A road, a building facade, poles carrying wires and trees, with raw Oakland label ids "
      "(so data/label_maps/oakland5.txt applies) in 'label' and ground-truth 'confidence'. "
      "Synthetic: the quick start's stand-in where the real Oakland scans are absent.");
  demo->add_option("--seed", o->seed, "Random seed; the same seed gives the same scene")
      ->required();
  demo->add_option("--out", o->out, "PCD file to write")->required();
  demo->callback([o, &action] { action = [o] { return SimDemo(*o); }; });
}

void AddFamily(CLI::App& sim, const std::string& family, Action& action) {
  auto o = std::make_shared<CaptureOptions>();
  o->family = family;
  const std::vector<std::string> sensors = sim::FamilySensors(family);
  std::string meant;
  for (const std::string& s : sensors) meant += (meant.empty() ? "" : ", ") + s;
  CLI::App* cmd =
      sim.add_subcommand(family, "Capture a randomized " + family + " scene (" + meant + ")");
  cmd->footer(
      "Writes DIR/cloud.pcd (x y z, sensor channels, label, instance, artifact), the images "
      "as PNG (depth 16-bit mm) and DIR/ground_truth.json. Label ids: core/sim/labels.h and "
      "data/label_maps/sim_" +
      family +
      ".txt. Sensor params: core/sim/laser.h, tof.h, "
      "kinect.h; scene params: core/sim/scenes.h. An unknown --param lists the valid keys.");
  cmd->add_option("--sensor", o->sensor, "laser, tof or kinect (default: " + sensors.front() + ")")
      ->check(CLI::IsMember({"laser", "tof", "kinect"}));
  cmd->add_option("--seed", o->seed, "Scene and noise seed; the same seed gives the same capture")
      ->required();
  cmd->add_option("--out", o->out, "Folder to write")->required();
  cmd->add_option("--param", o->params,
                  "KEY=VALUE override of a sensor or scene option (repeatable)");
  cmd->callback([o, &action] { action = [o] { return SimCapture(*o); }; });
}

}  // namespace

void AddSimCommand(CLI::App& app, Action& action) {
  CLI::App* sim =
      app.add_subcommand("sim", "Synthetic labeled scenes and virtual sensors (no server)");
  sim->require_subcommand(1);
  sim->footer(
      "percept sim demo --seed N --out FILE.pcd\n"
      "percept sim facade|tabletop|room|kitchen|localization [--sensor laser|tof|kinect] "
      "--seed N --out DIR [--param KEY=VALUE]...");
  AddDemo(*sim, action);
  for (const std::string& family : sim::SceneFamilies()) AddFamily(*sim, family, action);
}

}  // namespace percept::cli
