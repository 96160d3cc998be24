#include "core/sim/demo_scene.h"

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace percept::sim {
namespace {

constexpr int32_t kWire = 1100;
constexpr int32_t kPole = 1103;
constexpr int32_t kFacade = 1400;
constexpr int32_t kGround = 1200;
constexpr int32_t kVegetation = 1300;

struct LabeledPoint {
  Eigen::Vector3f p;
  int32_t label;
};

class SceneSampler {
 public:
  explicit SceneSampler(const DemoSceneOptions& options)
      : options_(options), rng_(options.seed), noise_(0.0, options.noise) {}

  double Uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng_); }
  int Count(double area) const {
    return static_cast<int>(area / (options_.point_spacing * options_.point_spacing));
  }
  void Add(double x, double y, double z, int32_t label) {
    points_.push_back(
        {Eigen::Vector3f(x + noise_(rng_), y + noise_(rng_), z + noise_(rng_)), label});
  }

  void Ground(double y0, double y1) {
    for (int i = 0, n = Count(options_.length * (y1 - y0)); i < n; ++i) {
      double x = Uniform(0, options_.length), y = Uniform(y0, y1);
      Add(x, y, 0.05 * std::sin(0.2 * x), kGround);
    }
  }

  // A wall in the plane y = y0 with recessed window openings in rows.
  void Facade(double y0, double height) {
    const double window_w = Uniform(1.0, 1.6), window_h = Uniform(1.2, 1.8);
    const double pitch_x = window_w + Uniform(1.5, 2.5), pitch_z = 3.2;
    for (int i = 0, n = Count(options_.length * height); i < n; ++i) {
      double x = Uniform(0, options_.length), z = Uniform(0, height);
      double fx = std::fmod(x, pitch_x), fz = std::fmod(z, pitch_z);
      bool window = z > 1.0 && fx > 0.5 && fx < 0.5 + window_w && fz > 0.9 && fz < 0.9 + window_h;
      Add(x, y0 + (window ? 0.25 : 0.0), z, kFacade);
    }
  }

  void Pole(double x, double y, double height, double radius) {
    for (int i = 0, n = Count(2 * M_PI * radius * height) * 2; i < n; ++i) {
      double a = Uniform(0, 2 * M_PI), z = Uniform(0, height);
      Add(x + radius * std::cos(a), y + radius * std::sin(a), z, kPole);
    }
  }

  // A sagging wire between two pole tops.
  void Wire(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double sag) {
    const int n = static_cast<int>((b - a).norm() / (options_.point_spacing * 0.7));
    for (int i = 0; i <= n; ++i) {
      double t = static_cast<double>(i) / n;
      Eigen::Vector3d p = a + t * (b - a);
      p.z() -= 4 * sag * t * (1 - t);
      Add(p.x(), p.y(), p.z(), kWire);
    }
  }

  void Tree(double x, double y) {
    const double trunk_h = Uniform(1.5, 3.0), crown_r = Uniform(1.5, 3.0);
    Pole(x, y, trunk_h, Uniform(0.12, 0.25));
    const Eigen::Vector3d centre(x, y, trunk_h + crown_r * 0.8);
    for (int i = 0, n = Count(4 * M_PI * crown_r * crown_r) * 2; i < n; ++i) {
      Eigen::Vector3d d(Uniform(-1, 1), Uniform(-1, 1), Uniform(-1, 1));
      if (d.squaredNorm() > 1 || d.squaredNorm() < 1e-6) continue;
      Eigen::Vector3d p = centre + crown_r * d.normalized() * std::cbrt(Uniform(0.3, 1.0));
      Add(p.x(), p.y(), p.z(), kVegetation);
    }
  }

  std::vector<LabeledPoint> Take() { return std::move(points_); }

 private:
  DemoSceneOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<> noise_;
  std::vector<LabeledPoint> points_;
};

void BuildStreet(SceneSampler& s, double length) {
  s.Ground(-8.0, 8.0);
  s.Facade(8.0, s.Uniform(9.0, 14.0));
  const double pole_h = s.Uniform(7.0, 9.0), spacing = s.Uniform(15.0, 22.0);
  Eigen::Vector3d previous_top;
  bool first = true;
  for (double x = s.Uniform(2.0, 6.0); x < length; x += spacing) {
    s.Pole(x, -6.0, pole_h, 0.15);
    Eigen::Vector3d top(x, -6.0, pole_h - 0.3);
    if (!first) {
      s.Wire(previous_top, top, 0.6);
      s.Wire(previous_top + Eigen::Vector3d(0, 0.6, 0), top + Eigen::Vector3d(0, 0.6, 0), 0.6);
    }
    previous_top = top;
    first = false;
  }
  for (double x = s.Uniform(5.0, 10.0); x < length - 2; x += s.Uniform(9.0, 16.0)) {
    s.Tree(x, s.Uniform(2.0, 5.5));
  }
}

}  // namespace

cloud::PointCloud MakeDemoStreet(const DemoSceneOptions& options) {
  SceneSampler sampler(options);
  BuildStreet(sampler, options.length);
  std::vector<LabeledPoint> points = sampler.Take();

  cloud::PointCloud cloud = cloud::MakeCloud(static_cast<uint32_t>(points.size()), 1,
                                             {{"x", cloud::DataType::kFloat32},
                                              {"y", cloud::DataType::kFloat32},
                                              {"z", cloud::DataType::kFloat32},
                                              {"label", cloud::DataType::kInt32},
                                              {"confidence", cloud::DataType::kFloat32}});
  cloud.frame_id = "demo_street";
  cloud.is_dense = true;
  const float ground_truth = 2.0f;
  for (size_t i = 0; i < points.size(); ++i) {
    uint8_t* out = cloud.PointData(i);
    std::memcpy(out, points[i].p.data(), 12);
    std::memcpy(out + 12, &points[i].label, 4);
    std::memcpy(out + 16, &ground_truth, 4);
  }
  return cloud;
}

}  // namespace percept::sim
