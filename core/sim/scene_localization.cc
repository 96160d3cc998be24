// The localization family (scenes.h): a room with chairs, Kurt3D-like
// six-wheeled robots (45 x 33 x 26 cm body, the cascade paper's section
// III), Volksbot-like aluminium-frame robots and people, standing at random
// non-overlapping positions and headings, scanned by a tilting laser at
// Kurt3D's scanner height (47 cm). Object frames: origin on the floor at
// the object's centre, x forward, z up.
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "core/cloud/io.h"
#include "core/sim/labels.h"
#include "core/sim/scene_builder.h"
#include "core/sim/scenes.h"

namespace percept::sim {
namespace {

using namespace labels::localization;
using internal::Builder;
using internal::Pose;

constexpr double kPi = std::numbers::pi;

void AddChair(Builder& b, const Eigen::Isometry3d& pose, bool fixed_size) {
  double w = b.Uniform(0.4, 0.5), seat = b.Uniform(0.42, 0.48), back = b.Uniform(0.35, 0.5);
  if (fixed_size) w = 0.45, seat = 0.45, back = 0.425;
  const int32_t id =
      b.Object(kChair, pose, {0, 0, (seat + back) / 2}, {w + 0.02, w + 0.02, seat + back + 0.02});
  const Material m = internal::Matte(b.Color(0.1f, 0.7f), static_cast<float>(b.Uniform(0.2, 0.6)));
  b.Part(MakeBox({w, w, 0.04}), pose * Pose({0, 0, seat - 0.02}), m, kChair, id);
  b.Part(MakeBox({0.03, w, back}), pose * Pose({-w / 2 + 0.015, 0, seat + back / 2}), m, kChair,
         id);
  for (int i = 0; i < 4; ++i) {
    const double x = (i & 1 ? 1 : -1) * (w / 2 - 0.03), y = (i & 2 ? 1 : -1) * (w / 2 - 0.03);
    b.Part(MakeCylinder(0.015, seat - 0.04, 10), pose * Pose({x, y, 0}), m, kChair, id);
  }
}

void AddKurt(Builder& b, const Eigen::Isometry3d& pose) {
  const int32_t id = b.Object(kKurt, pose, {0, 0, 0.235}, {0.53, 0.43, 0.47});
  const Material body = internal::Matte({0.7f, 0.1f, 0.1f}, 0.5f),
                 tyre = internal::Matte({0.08f, 0.08f, 0.08f}, 0.06f);
  b.Part(MakeBox({0.45, 0.33, 0.2}), pose * Pose({0, 0, 0.16}), body, kKurt, id);
  for (int i = 0; i < 6; ++i) {
    const double x = (i % 3 - 1) * 0.17, y = (i < 3 ? 1 : -1) * (i % 3 == 1 ? 0.19 : 0.175);
    b.Part(MakeCylinder(0.085, 0.04, 16), pose * Pose({x, y - 0.02, 0.085}, -kPi / 2, 0, 0), tyre,
           kKurt, id);
  }
  const Material scanner = internal::Matte({0.2f, 0.3f, 0.6f}, 0.4f);
  b.Part(MakeBox({0.15, 0.16, 0.19}), pose * Pose({0.08, 0, 0.355}), scanner, kKurt, id);
}

void AddVolksbot(Builder& b, const Eigen::Isometry3d& pose) {
  const Eigen::Vector3d size(0.58, 0.46, 0.5);
  const int32_t id = b.Object(kVolksbot, pose, {0, 0, 0.3}, {0.6, 0.58, 0.62});
  const Material alu = internal::Matte({0.75f, 0.75f, 0.78f}, 0.7f);
  const double z0 = 0.06, bar = 0.03;
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector3d at = Eigen::Vector3d::Zero(), extent = Eigen::Vector3d::Constant(bar);
      extent[axis] = size[axis];
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      at[u] = (k & 1 ? 0.5 : -0.5) * (size[u] - bar);
      at[v] = (k & 2 ? 0.5 : -0.5) * (size[v] - bar);
      at.z() += z0 + size.z() / 2;
      b.Part(MakeBox(extent), pose * Pose(at), alu, kVolksbot, id);
    }
  }
  const Material tyre = internal::Matte({0.1f, 0.1f, 0.1f}, 0.06f);
  for (double y : {-1.0, 1.0}) {
    b.Part(
        MakeCylinder(0.13, 0.05, 20),
        pose * Pose({0.1, y * (size.y() / 2 + 0.005) - (y < 0 ? 0.05 : 0), 0.13}, -kPi / 2, 0, 0),
        tyre, kVolksbot, id);
  }
  b.Part(MakeBox({size.x(), size.y(), 0.01}), pose * Pose({0, 0, z0 + size.z() - 0.005}),
         internal::Matte({0.2f, 0.2f, 0.2f}, 0.2f), kVolksbot, id);
  b.Part(MakeBox({0.3, 0.22, 0.03}), pose * Pose({0, 0, z0 + size.z() + 0.015}),
         internal::Matte({0.1f, 0.1f, 0.12f}, 0.1f), kVolksbot, id);
}

void AddBody(Builder& b, const Eigen::Isometry3d& pose, bool fixed_size) {
  const double drawn = b.Uniform(1.55, 1.95) / 1.75, s = fixed_size ? 1.0 : drawn;
  const int32_t id = b.Object(kPerson, pose, {0, 0, 0.88 * s}, {0.35 * s, 0.6 * s, 1.78 * s});
  const Material skin = internal::Matte({0.8f, 0.6f, 0.5f}, 0.5f),
                 cloth = internal::Matte(b.Color(0.1f, 0.8f), 0.4f);
  const Material trousers = internal::Matte(b.Color(0.05f, 0.4f), 0.3f);
  for (double y : {-0.1, 0.1}) {
    b.Part(MakeCone(0.065 * s, 0.085 * s, 0.85 * s, 12), pose * Pose({0, y * s, 0}), trousers,
           kPerson, id);
    b.Part(MakeCone(0.04 * s, 0.05 * s, 0.6 * s, 10), pose * Pose({0, y * 2.4 * s, 0.82 * s}),
           cloth, kPerson, id);
  }
  b.Part(MakeCylinder(0.17 * s, 0.6 * s, 16).Scaled({0.65, 1.0, 1.0}),
         pose * Pose({0, 0, 0.83 * s}), cloth, kPerson, id);
  b.Part(MakeSphere(0.11 * s, 16).Scaled({0.9, 0.85, 1.1}), pose * Pose({0, 0, 1.63 * s}), skin,
         kPerson, id);
}

// A person from a point model, upright and centred on the floor.
absl::Status AddModelPerson(Builder& b, const std::vector<Eigen::Vector3f>& model,
                            const Eigen::Isometry3d& pose) {
  Eigen::AlignedBox3f box;
  for (const auto& p : model) box.extend(p);
  if (model.empty())
    return absl::InvalidArgumentError("localization person_model has no finite point");
  const Eigen::Vector3f c = box.center();
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : model)
    points.emplace_back(p.x() - c.x(), p.y() - c.y(), p.z() - box.min().z());
  const Eigen::Vector3f extent = box.sizes();
  const int32_t id = b.Object(kPerson, pose, {0, 0, extent.z() / 2},
                              extent.cast<double>() + Eigen::Vector3d::Constant(0.04), "model");
  b.scene().AddPoints(points, 0.012f, pose,
                      Surface{internal::Matte(b.Color(0.2f, 0.8f), 0.45f), kPerson, id});
  return absl::OkStatus();
}

absl::StatusOr<std::vector<Eigen::Vector3f>> LoadPerson(const std::string& path) {
  auto cloud = cloud::ReadCloud(path);
  if (!cloud.ok()) return cloud.status();
  auto points = cloud::ReadPoints(*cloud);
  if (!points.ok()) return points.status();
  std::vector<Eigen::Vector3f> upright;
  Eigen::AlignedBox3f box;
  for (const auto& p : *points) {
    if (p.allFinite()) box.extend(p);
  }
  const bool camera_axes = box.sizes().y() > box.sizes().z();  // Kinect view: y down, tall in y.
  for (const auto& p : *points) {
    if (!p.allFinite()) continue;
    upright.push_back(camera_axes ? Eigen::Vector3f(p.z(), -p.x(), -p.y()) : p);
  }
  return upright;
}

}  // namespace

absl::StatusOr<Scene> MakeLocalization(const LocalizationOptions& o, uint64_t seed) {
  for (int n : {o.chairs, o.kurts, o.volksbots, o.people}) {
    if (n < 0 || n > 10)
      return absl::InvalidArgumentError(
          "localization chairs/kurts/volksbots/people must be in [0, 10]");
  }
  std::vector<Eigen::Vector3f> person;
  if (!o.person_model.empty()) {
    auto loaded = LoadPerson(o.person_model);
    if (!loaded.ok()) return loaded.status();
    person = std::move(*loaded);
  }
  Builder b("localization", seed);
  b.scene().classes = {{kFloor, "floor"},       {kWall, "wall"},    {kCeiling, "ceiling"},
                       {kClutter, "clutter"},   {kChair, "chair"},  {kKurt, "kurt"},
                       {kVolksbot, "volksbot"}, {kPerson, "person"}};
  const double w = b.Uniform(7, 10), d = b.Uniform(5, 7), h = 2.8;
  Material floor = internal::Matte({0.45f, 0.45f, 0.42f}, 0.35f);
  floor.texture = {Texture::Kind::kNoise, {0.4f, 0.4f, 0.38f}, 0.05};
  b.Part(MakePlane({w, d}), Pose({0, 0, 0}), floor, kFloor);
  b.Part(MakePlane({w, d}), Pose({0, 0, h}), internal::Matte({0.9f, 0.9f, 0.9f}, 0.8f), kCeiling);
  const Material paint = internal::Matte(b.Color(0.6f, 0.95f), 0.75f);
  for (double s : {-1.0, 1.0}) {
    b.Part(MakeBox({w, 0.1, h}), Pose({0, s * (d / 2 + 0.05), h / 2}), paint, kWall);
    b.Part(MakeBox({0.1, d, h}), Pose({s * (w / 2 + 0.05), 0, h / 2}), paint, kWall);
  }
  for (int i = 0, n = b.Int(1, 3); i < n; ++i) {
    const Eigen::Vector3d size(b.Uniform(0.6, 1.6), b.Uniform(0.4, 0.8), b.Uniform(0.7, 1.2));
    const Eigen::Isometry3d pose =
        Pose({b.Uniform(-w / 2 + 1, w / 2 - 1), d / 2 - size.y() / 2 - 0.05, 0});
    b.Part(MakeBox(size), pose * Pose({0, 0, size.z() / 2}), internal::Matte(b.Color(), 0.5f),
           kClutter, b.Object(kClutter, pose, {0, 0, size.z() / 2}, size));
  }
  const Eigen::Vector3d eye(-w / 2 + b.Uniform(0.8, 1.5), b.Uniform(-1, 1), 0.47);
  std::vector<Eigen::Vector2d> taken = {eye.head<2>()};
  const auto place = [&](double radius) {
    for (int attempt = 0;; ++attempt) {
      const Eigen::Vector2d c(b.Uniform(-w / 2 + 1.8, w / 2 - 0.6),
                              b.Uniform(-d / 2 + 0.6, d / 2 - 1.2));
      bool free = true;
      for (const auto& t : taken) free = free && (t - c).norm() > radius + 0.5;
      if (free || attempt > 100) {
        taken.push_back(c);
        return Pose({c.x(), c.y(), 0}, b.Uniform(-kPi, kPi));
      }
    }
  };
  for (int i = 0; i < o.chairs; ++i) AddChair(b, place(0.4), o.fixed_sizes);
  for (int i = 0; i < o.kurts; ++i) AddKurt(b, place(0.4));
  for (int i = 0; i < o.volksbots; ++i) AddVolksbot(b, place(0.45));
  for (int i = 0; i < o.people; ++i) {
    if (person.empty()) {
      AddBody(b, place(0.4), o.fixed_sizes);
    } else if (absl::Status s = AddModelPerson(b, person, place(0.4)); !s.ok()) {
      return s;
    }
  }
  b.scene().laser_pose = internal::LaserFacing(eye, {w / 2, 0, eye.z()}, 0);
  b.scene().camera_pose = internal::LookAt(eye + Eigen::Vector3d(0, 0, 0.5), {0, 0, 0.5});
  return b.Take();
}

}  // namespace percept::sim
