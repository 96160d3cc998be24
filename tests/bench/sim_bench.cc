// Benchmarks of core/sim: raw Embree casting (rays/s), the 1 M-ray tilting
// laser scan with noise and artefacts, the TOF + registered cameras and
// Kinect frames, and building each scene family with its BVH.
//   build/tests/bench/percept_bench_sim
#include <benchmark/benchmark.h>

#include <time.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>

#include "core/sim/kinect.h"
#include "core/sim/laser.h"
#include "core/sim/ray_caster.h"
#include "core/sim/scenes.h"
#include "core/sim/tof.h"

namespace percept::sim {
namespace {

// CPU seconds of the whole process (every thread): on a shared machine the
// wall-clock time depends on the others' load, this much less.
double ProcessCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Reports the process CPU milliseconds per iteration as a counter.
class CpuMeter {
 public:
  explicit CpuMeter(benchmark::State& state) : state_(state), start_(ProcessCpuSeconds()) {}
  ~CpuMeter() {
    state_.counters["process_cpu_ms"] =
        1e3 * (ProcessCpuSeconds() - start_) / static_cast<double>(state_.iterations());
  }

 private:
  benchmark::State& state_;
  double start_;
};

struct Fixture {
  Scene scene;
  std::unique_ptr<RayCaster> caster;
};

const Fixture& SceneOf(const std::string& family) {
  static std::map<std::string, std::unique_ptr<Fixture>> cache;
  auto& f = cache[family];
  if (!f) {
    SceneOptions options;
    f = std::make_unique<Fixture>(Fixture{*MakeScene(family, options), nullptr});
    f->caster = std::move(*RayCaster::Create(f->scene));
  }
  return *f;
}

// The 1 M-ray scan: 1001 beams (0.18 degree steps over 180) x 1000 lines
// (0.1 degree pitch steps over 100 degrees), noise and artefacts on.
LaserOptions MillionRays() {
  LaserOptions o;
  o.angular_step_deg = 0.18;
  o.pitch_min_deg = -50;
  o.pitch_max_deg = 49.95;
  o.pitch_step_deg = 0.1;
  return o;
}

void BM_CastRays(benchmark::State& state) {
  const Fixture& f = SceneOf("facade");
  std::vector<Ray> rays;
  for (int l = 0; l < 1000; ++l) {
    for (int b = 0; b < 1001; ++b) {
      const double yaw = (-90 + b * 0.18) * M_PI / 180, pitch = (-50 + l * 0.1 + 15) * M_PI / 180;
      Ray r;
      r.origin = f.scene.laser_pose.translation().cast<float>();
      r.direction = (f.scene.laser_pose.linear() * Eigen::Vector3d(std::cos(yaw) * std::cos(pitch),
                                                                   std::sin(yaw),
                                                                   std::cos(yaw) * std::sin(pitch)))
                        .cast<float>();
      rays.push_back(r);
    }
  }
  std::vector<Hit> hits;
  CpuMeter meter(state);
  for (auto _ : state) {
    f.caster->CastAll(rays, &hits, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(hits.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(rays.size()));
}
BENCHMARK(BM_CastRays)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LaserScan1M(benchmark::State& state, const std::string& family) {
  const Fixture& f = SceneOf(family);
  const LaserOptions o = MillionRays();
  uint64_t rays = 0;
  CpuMeter meter(state);
  for (auto _ : state) {
    auto out = ScanLaser(*f.caster, f.scene.laser_pose, o);
    rays += out->rays;
    benchmark::DoNotOptimize(out->cloud.data.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(rays));
}
BENCHMARK_CAPTURE(BM_LaserScan1M, facade, std::string("facade"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_LaserScan1M, kitchen, std::string("kitchen"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_TofFrame(benchmark::State& state) {
  const Fixture& f = SceneOf("tabletop");
  TofOptions o;
  o.registered_cameras = state.range(0) != 0;
  uint64_t rays = 0;
  CpuMeter meter(state);
  for (auto _ : state) {
    auto out = CaptureTof(*f.caster, f.scene.camera_pose, o);
    rays += out->rays;
    benchmark::DoNotOptimize(out->cloud.data.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(rays));
}
BENCHMARK(BM_TofFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_KinectFrame(benchmark::State& state) {
  const Fixture& f = SceneOf("room");
  uint64_t rays = 0;
  CpuMeter meter(state);
  for (auto _ : state) {
    auto out = CaptureKinect(*f.caster, f.scene.camera_pose, KinectOptions{});
    rays += out->rays;
    benchmark::DoNotOptimize(out->cloud.data.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(rays));
}
BENCHMARK(BM_KinectFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BuildScene(benchmark::State& state, const std::string& family) {
  SceneOptions options;
  size_t triangles = 0;
  for (auto _ : state) {
    options.seed++;
    auto scene = MakeScene(family, options);
    auto caster = RayCaster::Create(*scene);
    triangles = 0;
    for (const auto& m : scene->meshes()) triangles += m.mesh.triangles.size();
    benchmark::DoNotOptimize(caster->get());
  }
  state.counters["triangles"] = static_cast<double>(triangles);
}
BENCHMARK_CAPTURE(BM_BuildScene, facade, std::string("facade"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BuildScene, tabletop, std::string("tabletop"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BuildScene, room, std::string("room"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BuildScene, kitchen, std::string("kitchen"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BuildScene, localization, std::string("localization"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace percept::sim

BENCHMARK_MAIN();
