// Stages of the rgbd-mrf paper's two methods on one simulated 640 x 480
// room frame (seed 700001; the MRF trained on 8 other rooms, seeds
// 710001..710008): hole filling, depth-aware SLIC, region features (SIFT and
// FPFH halves), the whole MRF labeling (with the wall time of each stage as
// counters: words, energy, LP inference) and the geometric baseline (its
// stages as counters). CPU times are of the whole process (all threads), so
// they stay meaningful on a loaded machine; wall times need a quiet one.
// Run alone: build/tests/bench/percept_bench_rgbd (about a minute).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>

#include "core/rgbd/datasets.h"
#include "core/rgbd/features.h"
#include "core/rgbd/geometric.h"
#include "core/rgbd/mrf.h"

namespace percept::rgbd {
namespace {

const LabeledFrame& TestFrame() {
  static const LabeledFrame f = [] {
    auto r = SimRoomFrame(700001);
    if (!r.ok()) {
      std::cerr << r.status() << "\n";
      std::exit(1);
    }
    return *std::move(r);
  }();
  return f;
}

const MrfModel& Model() {
  static const MrfModel m = [] {
    std::vector<LabeledFrame> train;
    for (uint64_t seed = 710001; seed <= 710008; ++seed) train.push_back(*SimRoomFrame(seed));
    auto r = TrainMrf(train, {});
    if (!r.ok()) {
      std::cerr << r.status() << "\n";
      std::exit(1);
    }
    return *std::move(r);
  }();
  return m;
}

void BM_HoleFilling(benchmark::State& state) {
  const Frame& f = TestFrame().frame;
  for (auto _ : state) benchmark::DoNotOptimize(FillDepthHoles(f, {}));
}
BENCHMARK(BM_HoleFilling)->MeasureProcessCPUTime()->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Slic(benchmark::State& state) {
  const FilledFrame filled = *FillDepthHoles(TestFrame().frame, {});
  SlicOptions o;
  o.metric = state.range(0) != 0;
  o.iterations = static_cast<int>(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(Oversegment(filled.frame, o));
}
BENCHMARK(BM_Slic)
    ->Args({0, 10})
    ->Args({0, 5})
    ->Args({0, 1})
    ->Args({1, 10})
    ->ArgNames({"metric", "iterations"})
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_Features(benchmark::State& state) {
  const FilledFrame filled = *FillDepthHoles(TestFrame().frame, {});
  const Superpixels sp = *Oversegment(filled.frame, {});
  for (auto _ : state) benchmark::DoNotOptimize(ComputeRegionFeatures(filled.frame, sp, {}));
  state.counters["regions"] = sp.count;
}
BENCHMARK(BM_Features)->MeasureProcessCPUTime()->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Sift(benchmark::State& state) {
  const FilledFrame filled = *FillDepthHoles(TestFrame().frame, {});
  const Superpixels sp = *Oversegment(filled.frame, {});
  for (auto _ : state) benchmark::DoNotOptimize(AppearanceFeatures(filled.frame, sp, {}));
}
BENCHMARK(BM_Sift)->MeasureProcessCPUTime()->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Fpfh(benchmark::State& state) {
  const FilledFrame filled = *FillDepthHoles(TestFrame().frame, {});
  const Superpixels sp = *Oversegment(filled.frame, {});
  FeatureOptions o;
  o.surface_stride = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(ShapeFeatures(filled.frame, sp, o));
}
BENCHMARK(BM_Fpfh)
    ->Arg(4)
    ->Arg(6)
    ->Arg(8)
    ->ArgName("stride")
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The whole MRF labeling; counters: mean seconds of each stage.
void BM_MrfFrame(benchmark::State& state) {
  const MrfModel& m = Model();
  MrfWeights w = m.options.weights;
  w.normals = w.depth = state.range(0) / 10.0;
  StageSeconds sum;
  int n = 0, lp_nodes = 0;
  for (auto _ : state) {
    auto r = LabelMrf(m, TestFrame().frame, {}, &w);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    sum.holes += r->seconds.holes, sum.slic += r->seconds.slic;
    sum.features += r->seconds.features, sum.words += r->seconds.words;
    sum.energy += r->seconds.energy, sum.inference += r->seconds.inference;
    lp_nodes = r->lp_nodes;
    ++n;
  }
  state.counters["holes_s"] = sum.holes / n;
  state.counters["slic_s"] = sum.slic / n;
  state.counters["features_s"] = sum.features / n;
  state.counters["words_s"] = sum.words / n;
  state.counters["energy_s"] = sum.energy / n;
  state.counters["inference_s"] = sum.inference / n;
  state.counters["lp_nodes"] = lp_nodes;
}
BENCHMARK(BM_MrfFrame)
    ->Arg(0)
    ->Arg(2)
    ->Arg(10)
    ->ArgName("regul_x10")
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The whole baseline; counters: mean seconds of each stage.
void BM_Geometric(benchmark::State& state) {
  GeometricSeconds sum;
  int n = 0, voxels = 0;
  for (auto _ : state) {
    auto r = SegmentGeometric(TestFrame().frame, {});
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    sum.voxels += r->seconds.voxels, sum.outliers += r->seconds.outliers;
    sum.ground += r->seconds.ground;
    sum.walls += r->seconds.walls, sum.objects += r->seconds.objects;
    sum.pixels += r->seconds.pixels;
    voxels = r->voxels;
    ++n;
  }
  state.counters["voxels_s"] = sum.voxels / n;
  state.counters["outliers_s"] = sum.outliers / n;
  state.counters["ground_s"] = sum.ground / n;
  state.counters["walls_s"] = sum.walls / n;
  state.counters["objects_s"] = sum.objects / n;
  state.counters["pixels_s"] = sum.pixels / n;
  state.counters["voxels"] = voxels;
}
BENCHMARK(BM_Geometric)->MeasureProcessCPUTime()->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace percept::rgbd

BENCHMARK_MAIN();
