// Tabletop categorization (bln paper) hot paths: one scene end to end
// (segmentation + features + inference) on a real mOSD Kinect cloud and on
// a simulated composite-sensor view, segmentation alone, and training on
// the simulated set (features of every view, EM discretization, counting).
//   PERCEPT_SHARED_DATA=../shared/data build/tests/bench/percept_bench_tabletop
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <optional>

#include "core/cloud/io.h"
#include "core/tabletop/categorizer.h"
#include "tests/core/tabletop/sim_views.h"

namespace percept::tabletop {
namespace {

constexpr int kTrainScenes = 40;

using testing::SimView;

SimView Simulated(uint64_t seed) {
  auto v = testing::SimulateView(seed);
  if (!v.ok()) std::abort();
  return *std::move(v);
}

const std::vector<SimView>& TrainingSet() {
  static const std::vector<SimView> views = [] {
    std::vector<SimView> out;
    for (int k = 1; k <= kTrainScenes; ++k) out.push_back(Simulated(k));
    return out;
  }();
  return views;
}

using testing::SimOptions;

const std::vector<std::string>& kClasses = testing::SimCategories();

std::vector<TrainingView> Views(const std::vector<SimView>& sims) {
  std::vector<TrainingView> views;
  for (const auto& s : sims) views.push_back(s.View());
  return views;
}

const Categorizer& SimModel() {
  static const Categorizer model =
      *Categorizer::Train(Views(TrainingSet()), kClasses, DefaultDeclarations(), SimOptions());
  return model;
}

void BM_TrainSimulated(benchmark::State& state) {
  const auto views = Views(TrainingSet());
  for (auto _ : state) {
    auto c = Categorizer::Train(views, kClasses, DefaultDeclarations(), SimOptions());
    if (!c.ok()) state.SkipWithError(std::string(c.status().message()).c_str());
    benchmark::DoNotOptimize(c);
  }
  state.counters["scenes"] = kTrainScenes;
}
BENCHMARK(BM_TrainSimulated)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_CategorizeSimulatedScene(benchmark::State& state) {
  const Categorizer& model = SimModel();
  const SimView view = Simulated(100001);
  size_t objects = 0;
  for (auto _ : state) {
    auto r = model.Categorize(view.cloud, view.images);
    if (!r.ok()) state.SkipWithError(std::string(r.status().message()).c_str());
    objects = r.ok() ? r->objects.size() : 0;
  }
  state.counters["objects"] = static_cast<double>(objects);
  state.counters["points"] = static_cast<double>(view.cloud.size());
}
BENCHMARK(BM_CategorizeSimulatedScene)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

std::optional<cloud::PointCloud> Mosd(int n) {
  const char* root = std::getenv("PERCEPT_SHARED_DATA");
  if (root == nullptr) return std::nullopt;
  auto c = cloud::ReadCloud(std::string(root) + "/mosd/learn" + std::to_string(n) + ".pcd");
  if (!c.ok()) return std::nullopt;
  return *std::move(c);
}

void BM_SegmentMosd(benchmark::State& state) {
  const auto cloud = Mosd(36);
  if (!cloud) return state.SkipWithError("PERCEPT_SHARED_DATA/mosd is missing");
  for (auto _ : state) benchmark::DoNotOptimize(Segment(*cloud, {}));
  state.counters["points"] = static_cast<double>(cloud->size());
}
BENCHMARK(BM_SegmentMosd)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_CategorizeMosdScene(benchmark::State& state) {
  const auto train = Mosd(0), test = Mosd(36);
  if (!train || !test) return state.SkipWithError("PERCEPT_SHARED_DATA/mosd is missing");
  auto raw = *cloud::ReadIntField(*train, "label");
  TrainingView view{&*train, {}, {}, {}, "learn0"};
  for (int32_t l : raw) {
    view.category.push_back(l >= 20 ? 0 : -1);
    view.instance.push_back(l >= 20 ? l / 10 : -1);
  }
  const auto model = Categorizer::Train({view}, {"box"}, DefaultDeclarations(), {});
  if (!model.ok()) return state.SkipWithError(std::string(model.status().message()).c_str());
  for (auto _ : state) benchmark::DoNotOptimize(model->Categorize(*test, {}));
  state.counters["points"] = static_cast<double>(test->size());
}
BENCHMARK(BM_CategorizeMosdScene)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace
}  // namespace percept::tabletop

BENCHMARK_MAIN();
