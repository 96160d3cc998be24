// Benchmark of the whole occlusion-completion pipeline of the amn paper
// (sections 3 and 4) on one simulated facade of about 100 k points: a
// core/sim facade 70 m wide (four floors, five trees) scanned by the tilting
// LMS200 of the section-4 experiment (0.25 degree steps, about 5 cm point
// spacing), labeled by an amn trained on two other seeds, then completed
// (windows, wall, gutter) with the scan's sensor origin as the viewpoint,
// as the CompleteOcclusions RPC does (veil, mixed-pixel and free-space
// filters on). Wall clock per iteration; counters: the stage
// seconds (label = amn features + inference; entities, subclasses,
// matching, meshes from core/completion), process_cpu_ms (CPU time of all
// threads per iteration) and load_1min (the machine's load average when the
// benchmark ran: the machine is shared, so wall times are skewed by it).
//
//  BM_LabelAndComplete   label + complete the 100 k-point scan (target < 3 s)
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/amn/amn.h"
#include "core/cloud/label_map.h"
#include "core/completion/completion.h"
#include "core/sim/laser.h"
#include "core/sim/ray_caster.h"
#include "core/sim/scenes.h"
#include "tests/bench/completion_laser.h"

namespace percept {
namespace {

struct Fixture {
  amn::Model model;
  cloud::PointCloud scan;
  cloud::Points points;
  std::vector<int32_t> classes;
};

std::optional<cloud::PointCloud> ScanFacade(const sim::FacadeOptions& options, uint64_t seed) {
  auto scene = sim::MakeFacade(options, seed);
  if (!scene.ok()) return std::nullopt;
  auto caster = sim::RayCaster::Create(*scene);
  if (!caster.ok()) return std::nullopt;
  auto out = sim::ScanLaser(**caster, scene->laser_pose, bench::FacadeExperimentLaser(seed));
  if (!out.ok()) return std::nullopt;
  return std::move(out->cloud);
}

// Trained once: seeds 1 and 2 of the 24 m facade; the scan: seed 201, 70 m.
const Fixture* Setup() {
  static std::optional<Fixture> fixture;
  if (fixture) return &*fixture;
  auto map =
      cloud::LabelMap::Load(std::string(PERCEPT_SOURCE_DIR) + "/data/label_maps/sim_facade.txt");
  if (!map.ok()) return nullptr;
  std::vector<cloud::LabeledCloud> train;
  for (uint64_t seed : {1, 2}) {
    auto scan = ScanFacade(sim::FacadeOptions{}, seed);
    if (!scan) return nullptr;
    auto labeled = cloud::ApplyLabelMap(*std::move(scan), *map, "train");
    if (!labeled.ok()) return nullptr;
    train.push_back(*std::move(labeled));
  }
  auto model = amn::Train(train, map->class_names(), amn::Options{});
  if (!model.ok()) return nullptr;
  sim::FacadeOptions wide;
  wide.width = 70;
  wide.floors = 4;
  wide.trees = 5;
  auto scan = ScanFacade(wide, 201);
  if (!scan) return nullptr;
  auto points = cloud::ReadPoints(*scan);
  if (!points.ok()) return nullptr;
  const auto& names = map->class_names();
  std::vector<int32_t> classes;
  for (const char* name : {"window", "wall", "gutter"}) {
    classes.push_back(
        static_cast<int32_t>(std::find(names.begin(), names.end(), name) - names.begin()));
  }
  fixture = Fixture{*std::move(model), *std::move(scan), *std::move(points), classes};
  return &*fixture;
}

double ProcessCpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

void BM_LabelAndComplete(benchmark::State& state) {
  const Fixture* f = Setup();
  if (!f) {
    state.SkipWithError("could not build the facade fixture");
    return;
  }
  std::map<std::string, double> stages;
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto labeling = amn::Label(f->model, f->scan);
    if (!labeling.ok()) {
      state.SkipWithError(std::string(labeling.status().message()).c_str());
      return;
    }
    stages["label_s"] +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // The scan's sensor origin is the viewpoint, as the CompleteOcclusions RPC passes it.
    completion::Options options;
    options.viewpoint = f->scan.sensor_origin.translation().cast<float>();
    auto result = completion::Complete(f->points, labeling->labels, f->classes, options);
    if (!result.ok()) {
      state.SkipWithError(std::string(result.status().message()).c_str());
      return;
    }
    for (const auto& [stage, seconds] : result->seconds) stages[stage + "_s"] += seconds;
    benchmark::DoNotOptimize(result->meshes.data());
  }
  const double n = static_cast<double>(state.iterations());
  for (const auto& [stage, seconds] : stages) state.counters[stage] = seconds / n;
  state.counters["process_cpu_ms"] = 1e3 * (ProcessCpuSeconds() - cpu_start) / n;
  state.counters["points"] = static_cast<double>(f->points.size());
  double load[1] = {0};
  if (getloadavg(load, 1) == 1) state.counters["load_1min"] = load[0];
}
BENCHMARK(BM_LabelAndComplete)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace percept

BENCHMARK_MAIN();
