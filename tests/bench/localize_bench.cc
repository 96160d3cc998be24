// One scan through the whole localizer (render, detect, ray-cast, match,
// evaluate: the acceptance's "processing one scan"), timed by Google
// Benchmark. Needs saved cascades: PERCEPT_LOCALIZE_CASCADES=DIR with
// <class>_<depth|reflectance>.xml as percept_localize_eval --save writes;
// skipped without. Point models: each class's first instance in
// simulated localization scan 1001 (fixed sizes, surface samples, as the
// eval's defaults); the scan: localization seed 1 (fixed sizes).
// Arguments: the LocalizeOptions threads (detections localized at once).
// Counters: per-stage milliseconds of the last iteration (ray cast, match,
// evaluate summed over detections) and the detections kept. Also neural
// gas alone (BM_NeuralGas).
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/localize/localizer.h"
#include "core/localize/neural_gas.h"
#include "core/localize/opencv_xml.h"
#include "core/sim/simulate.h"

namespace percept::localize {
namespace {

struct Setup {
  std::vector<ClassModel> models;
  sim::Simulation scan;
  std::string error;
};

const Setup& GetSetup() {
  static const Setup setup = [] {
    Setup s;
    const char* dir = std::getenv("PERCEPT_LOCALIZE_CASCADES");
    if (!dir) {
      s.error = "set PERCEPT_LOCALIZE_CASCADES to a folder of saved cascades";
      return s;
    }
    auto train = sim::Simulate({"localization", "laser", 1001, {{"fixed_sizes", "1"}}});
    auto scan = sim::Simulate({"localization", "laser", 1, {{"fixed_sizes", "1"}}});
    if (!train.ok() || !scan.ok()) {
      s.error = "simulation failed";
      return s;
    }
    s.scan = std::move(*scan);
    for (const ObjectClass& c : DefaultClasses()) {
      ClassModel m;
      m.object = c;
      for (const bool depth : {true, false}) {
        auto cascade = ReadOpenCvCascade(std::string(dir) + "/" + c.name +
                                         (depth ? "_depth.xml" : "_reflectance.xml"));
        if (!cascade.ok()) {
          s.error = std::string(cascade.status().message());
          return s;
        }
        (depth ? m.depth : m.reflectance) = std::move(*cascade);
      }
      for (const sim::Object& o : train->scene.objects)
        if (o.label == c.label && m.points.empty())
          m.points = sim::SampleObjectSurface(train->scene, o.instance, 0.005);
      if (absl::Status st = Prepare(&m, NeuralGasOptions{}, 0.01); !st.ok()) {
        s.error = std::string(st.message());
        return s;
      }
      s.models.push_back(std::move(m));
    }
    return s;
  }();
  return setup;
}

void BM_LocalizeScan(benchmark::State& state) {
  const Setup& s = GetSetup();
  if (!s.error.empty()) {
    state.SkipWithError(s.error.c_str());
    return;
  }
  LocalizeOptions o;
  o.floor_height = 0;
  o.detect.min_neighbors = 1;  // As percept_localize_eval.
  o.threads = static_cast<int>(state.range(0));
  LocalizeTimings last;
  size_t objects = 0;
  for (auto _ : state) {
    auto result = Localize(s.models, s.scan.output.cloud, o);
    if (!result.ok()) {
      state.SkipWithError(std::string(result.status().message()).c_str());
      return;
    }
    last = result->timings;
    objects = result->objects.size();
    benchmark::DoNotOptimize(result->objects.data());
  }
  state.counters["render_ms"] = last.render_ms;
  state.counters["detect_ms"] = last.detect_ms;
  state.counters["raycast_ms"] = last.raycast_ms;
  state.counters["match_ms"] = last.match_ms;
  state.counters["evaluate_ms"] = last.evaluate_ms;
  state.counters["objects"] = static_cast<double>(objects);
}
BENCHMARK(BM_LocalizeScan)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Neural gas with the paper's parameters (250 samples, t_max 10000) on
// `range(0)` points of a curved 1 m x 1 m patch (a detection's data or a
// model's visible side): twice per localized detection.
void BM_NeuralGas(benchmark::State& state) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0, 1);
  cloud::Points points;
  for (int64_t i = 0; i < state.range(0); ++i) {
    const float x = u(rng), y = u(rng);
    points.emplace_back(x, y, 0.2f * std::sin(3 * x) * std::cos(2 * y));
  }
  for (auto _ : state) {
    auto samples = NeuralGas(points, NeuralGasOptions{});
    if (!samples.ok()) {
      state.SkipWithError(std::string(samples.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(samples->data());
  }
}
BENCHMARK(BM_NeuralGas)->Arg(500)->Arg(3000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace percept::localize

BENCHMARK_MAIN();
