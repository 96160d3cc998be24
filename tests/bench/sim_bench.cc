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

#include "core/cloud/point_cloud.h"
#include "core/sim/kinect.h"
#include "core/sim/labels.h"
#include "core/sim/laser.h"
#include "core/sim/ray_caster.h"
#include "core/sim/scenes.h"
#include "core/sim/simulate.h"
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

// Noise statistics, measured (not timed): each runs once and reports what the
// sensor produced on a plane against what its options say, as counters.
Scene Wall(double distance, float reflectance) {
  Scene scene;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(distance, 0, 0);
  pose.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Material m;
  m.reflectance = reflectance;
  scene.AddMesh(MakePlane({40, 40}), pose, Surface{m, 1, 0});
  return scene;
}

Eigen::Isometry3d CameraFacingX() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return pose;
}

// Sigma of (measured - true) range along each ray; `scale` divides each error first.
template <typename Scale>
double RangeSigma(const cloud::PointCloud& cloud, double distance, Scale scale) {
  auto points = *cloud::ReadPoints(cloud);
  double sum = 0, sum2 = 0;
  size_t n = 0;
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    const double r = p.norm(), truth = distance * r / p.x(), e = (r - truth) / scale(p, truth);
    sum += e;
    sum2 += e * e;
    ++n;
  }
  return std::sqrt(sum2 / n - (sum / n) * (sum / n));
}

void BM_NoiseLaser(benchmark::State& state) {
  const Scene scene = Wall(5, 0.5f);
  auto caster = std::move(*RayCaster::Create(scene));
  LaserOptions o;
  o.fov_deg = 30;
  o.pitch_min_deg = -15;
  o.pitch_max_deg = 15;
  o.mixed_pixel_probability = 0;
  double sigma = 0;
  for (auto _ : state) {
    sigma = RangeSigma(ScanLaser(*caster, Eigen::Isometry3d::Identity(), o)->cloud, 5,
                       [](const Eigen::Vector3f&, double) { return 1.0; });
  }
  state.counters["sigma_mm"] = 1e3 * sigma;
  state.counters["option_sigma_mm"] = 1e3 * o.range_sigma;
}
BENCHMARK(BM_NoiseLaser)->Iterations(1);

// TOF: errors divided by the sigma the model predicts from amplitude; 1 = as documented.
void BM_NoiseTof(benchmark::State& state) {
  const double distance = state.range(0) / 10.0;
  const float reflectance = static_cast<float>(state.range(1)) / 100.0f;
  const Scene scene = Wall(distance, reflectance);
  auto caster = std::move(*RayCaster::Create(scene));
  TofOptions o;
  o.flying_pixel_probability = 0;
  o.amplitude_noise = 0;
  o.registered_cameras = false;
  double ratio = 0, sigma = 0;
  for (auto _ : state) {
    const cloud::PointCloud cloud = CaptureTof(*caster, CameraFacingX(), o)->cloud;
    const auto predicted = [&](const Eigen::Vector3f& p, double range) {
      const double amplitude = o.amplitude_at_1m * reflectance * p.x() / p.norm() / (range * range);
      return o.sigma_reference * o.reference_amplitude / amplitude;
    };
    ratio = RangeSigma(cloud, distance, predicted);
    sigma = RangeSigma(cloud, distance, [](const Eigen::Vector3f&, double) { return 1.0; });
  }
  state.counters["sigma_mm"] = 1e3 * sigma;
  state.counters["sigma_over_model"] = ratio;
}
BENCHMARK(BM_NoiseTof)->Args({10, 80})->Args({20, 50})->Args({30, 20})->Iterations(1);

// Kinect depth sigma with and without disparity quantization against c z^2.
void BM_NoiseKinect(benchmark::State& state) {
  const double z = state.range(0) / 10.0;
  const Scene scene = Wall(z, 0.5f);
  auto caster = std::move(*RayCaster::Create(scene));
  KinectOptions o;
  o.disparity_subpixel = static_cast<int>(state.range(1));
  double sigma = 0;
  for (auto _ : state) {
    auto points = *cloud::ReadPoints(CaptureKinect(*caster, CameraFacingX(), o)->cloud);
    double sum = 0, sum2 = 0;
    size_t n = 0;
    for (const Eigen::Vector3f& p : points) {
      if (!p.allFinite()) continue;
      sum += p.x() - z;
      sum2 += (p.x() - z) * (p.x() - z);
      ++n;
    }
    sigma = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  }
  state.counters["sigma_mm"] = 1e3 * sigma;
  state.counters["model_sigma_mm"] = 1e3 * o.sigma_coefficient * z * z;
}
BENCHMARK(BM_NoiseKinect)
    ->Args({10, 0})
    ->Args({20, 0})
    ->Args({35, 0})
    ->Args({20, 8})
    ->Args({35, 8})
    ->Iterations(1);

// Artefact shares over library scenes (seeds 1..5) as counters.
void BM_Artefacts(benchmark::State& state, const std::string& family, const std::string& sensor) {
  std::map<int, double> artifacts;
  double valid = 0, total = 0, label_points = 0, glass_displaced = 0;
  for (auto _ : state) {
    for (uint64_t seed = 1; seed <= 5; ++seed) {
      auto sim = Simulate({family, sensor, seed, {}});
      auto artifact = *cloud::ReadIntField(sim->output.cloud, "artifact");
      auto label = *cloud::ReadIntField(sim->output.cloud, "label");
      auto points = *cloud::ReadPoints(sim->output.cloud);
      for (size_t i = 0; i < artifact.size(); ++i) {
        ++total;
        artifacts[artifact[i]]++;
        valid += points[i].allFinite();
        if (label[i] == labels::tabletop::kGlass && points[i].allFinite()) {
          ++label_points;
          glass_displaced += artifact[i] == static_cast<int>(Artifact::kGlassDisplaced);
        }
      }
    }
  }
  state.counters["valid_share"] = valid / total;
  for (const auto& [code, count] : artifacts) {
    if (code != 0) state.counters["artifact_" + std::to_string(code) + "_share"] = count / total;
  }
  if (family == "tabletop")
    state.counters["glass_points_displaced_share"] = glass_displaced / label_points;
}
BENCHMARK_CAPTURE(BM_Artefacts, facade_laser, std::string("facade"), std::string("laser"))
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Artefacts, tabletop_tof, std::string("tabletop"), std::string("tof"))
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Artefacts, tabletop_kinect, std::string("tabletop"), std::string("kinect"))
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Artefacts, room_kinect, std::string("room"), std::string("kinect"))
    ->Iterations(1);

}  // namespace
}  // namespace percept::sim

BENCHMARK_MAIN();
