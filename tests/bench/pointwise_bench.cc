// Throughput of the pointwise hot paths on one real Oakland scan
// (oakland_part3_ao, about 100 k points), in-process: features, inference on
// precomputed features, and Label (features + inference). Reads the scan
// from $PERCEPT_SHARED_DATA/oakland; each benchmark reports points/s and
// skips with an error when the data is absent. Times are wall clock (the
// features use every core); process_cpu_ms is the CPU time of all threads.
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <benchmark/benchmark.h>

#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/pointwise/pointwise.h"
#include "tests/oakland_data.h"

namespace percept {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  cloud::PointCloud cloud;
  cloud::Points points;
  pointwise::Model model;
};

// Loads the benchmarked scan and trains a small model on another one; null
// (with `error` set) when the data is missing.
const Fixture* GetFixture(std::string* error) {
  static const std::unique_ptr<Fixture> fixture = [&]() -> std::unique_ptr<Fixture> {
    const auto scan = testdata::OaklandFile("ao"), training = testdata::OaklandFile("am");
    if (!scan || !training) return nullptr;
    auto map = cloud::LabelMap::Load(testdata::OaklandLabelMapPath());
    auto cloud = cloud::ReadOakland(scan->string());
    auto train_cloud = cloud::ReadOakland(training->string());
    if (!map.ok() || !cloud.ok() || !train_cloud.ok()) return nullptr;
    auto labeled = cloud::ApplyLabelMap(*std::move(train_cloud), *map);
    auto points = cloud::ReadPoints(*cloud);
    if (!labeled.ok() || !points.ok()) return nullptr;
    pointwise::Options options;
    options.max_training_points = 30000;
    options.max_iterations = 100;
    auto model = pointwise::Train({*std::move(labeled)}, map->class_names(), options);
    if (!model.ok()) return nullptr;
    return std::make_unique<Fixture>(
        Fixture{*std::move(cloud), *std::move(points), *std::move(model)});
  }();
  if (!fixture) *error = "needs $PERCEPT_SHARED_DATA/oakland and data/label_maps/oakland5.txt";
  return fixture.get();
}

// CPU seconds of the whole process (every thread) so far.
double ProcessCpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

// Points/s (items_per_second, wall clock) and the process CPU time per
// iteration, which on a shared machine says more than wall time.
void SetPointRate(benchmark::State& state, size_t points, double cpu_start) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * points));
  state.counters["points"] = static_cast<double>(points);
  state.counters["process_cpu_ms"] =
      1e3 * (ProcessCpuSeconds() - cpu_start) / static_cast<double>(state.iterations());
}

void BM_Features(benchmark::State& state) {
  std::string error;
  const Fixture* f = GetFixture(&error);
  if (!f) return state.SkipWithError(error.c_str());
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    auto features = features::ComputeFeatures(f->points, f->model.feature_options());
    if (!features.ok())
      return state.SkipWithError(std::string(features.status().message()).c_str());
    benchmark::DoNotOptimize(features->data());
  }
  SetPointRate(state, f->points.size(), cpu_start);
}

void BM_Inference(benchmark::State& state) {
  std::string error;
  const Fixture* f = GetFixture(&error);
  if (!f) return state.SkipWithError(error.c_str());
  const auto features = features::ComputeFeatures(f->points, f->model.feature_options());
  if (!features.ok()) return state.SkipWithError(std::string(features.status().message()).c_str());
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    Eigen::MatrixXf p = f->model.Probabilities(*features);
    benchmark::DoNotOptimize(p.data());
  }
  SetPointRate(state, f->points.size(), cpu_start);
}

void BM_Label(benchmark::State& state) {
  std::string error;
  const Fixture* f = GetFixture(&error);
  if (!f) return state.SkipWithError(error.c_str());
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    auto labeling = pointwise::Label(f->model, f->cloud);
    if (!labeling.ok())
      return state.SkipWithError(std::string(labeling.status().message()).c_str());
    benchmark::DoNotOptimize(labeling->labels.data());
  }
  SetPointRate(state, f->cloud.size(), cpu_start);
}

BENCHMARK(BM_Features)->Name("pointwise/features")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Inference)->Name("pointwise/inference")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Label)->Name("pointwise/label")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace percept

BENCHMARK_MAIN();
