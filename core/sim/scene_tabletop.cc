// The tabletop family (scenes.h): a table against a wall with objects
// placed at random, non-overlapping (or, with touching_probability, touching)
// footprints. Vessels hold contents at a hot, cold or room temperature; a
// vessel's outer surface takes part of its contents' temperature.
#include <cmath>
#include <numbers>

#include "core/sim/labels.h"
#include "core/sim/scene_builder.h"
#include "core/sim/scenes.h"

namespace percept::sim {
namespace {

using namespace labels::tabletop;
using internal::Builder;
using internal::Pose;

constexpr double kPi = std::numbers::pi;
constexpr float kRoom = 22.0f;

struct Placed {
  Eigen::Vector2d centre;
  double radius;
};

struct Table {
  double height, length, depth;
  std::vector<Placed> placed;
};

// A free footprint of `radius` on the table top, or false after many tries.
bool Place(Builder& b, Table& t, double radius, double touching, Eigen::Vector2d* at) {
  for (int attempt = 0; attempt < 200; ++attempt) {
    Eigen::Vector2d c(b.Uniform(-t.length / 2 + radius + 0.03, t.length / 2 - radius - 0.03),
                      b.Uniform(-t.depth / 2 + radius + 0.03, t.depth / 2 - radius - 0.03));
    if (!t.placed.empty() && b.Chance(touching)) {
      const Placed& other = t.placed[b.Int(0, static_cast<int>(t.placed.size()) - 1)];
      const double a = b.Uniform(0, 2 * kPi);
      c = other.centre +
          (other.radius + radius + 0.002) * Eigen::Vector2d(std::cos(a), std::sin(a));
      if (std::abs(c.x()) > t.length / 2 - radius || std::abs(c.y()) > t.depth / 2 - radius)
        continue;
    }
    bool free = true;
    for (const Placed& p : t.placed)
      free = free && (p.centre - c).norm() >= p.radius + radius + 0.001;
    if (!free) continue;
    t.placed.push_back({c, radius});
    *at = c;
    return true;
  }
  return false;
}

// Contents temperature and its kind name.
std::pair<float, std::string> Contents(Builder& b, const TabletopOptions& o) {
  const double u = b.Uniform(0, 1);
  if (u < o.hot_probability) return {static_cast<float>(b.Uniform(50, 80)), "hot"};
  if (u < o.hot_probability + o.cold_probability)
    return {static_cast<float>(b.Uniform(3, 10)), "cold"};
  return {kRoom, "room"};
}

Material Warmed(Material m, float contents, double share) {
  m.temperature = static_cast<float>(kRoom + share * (contents - kRoom));
  return m;
}

void AddVessel(Builder& b, const TabletopOptions& o, int32_t label, const Eigen::Isometry3d& pose,
               double radius, double height, int32_t table) {
  const auto [temperature, kind] = Contents(b, o);
  const double reach = label == kMug ? radius + 0.055 : radius + 0.005;  // Mugs: the handle.
  const int32_t id = b.Object(label, pose, {0, 0, height / 2},
                              {2 * reach, 2 * radius + 0.02, height + 0.01}, kind, table);
  b.scene().objects.back().temperature = temperature;
  const bool glass = label == kGlass || (label == kBottle && b.Chance(0.7));
  Material body = glass ? internal::Glass() : internal::Matte(b.Color(0.2f, 0.9f), 0.6f);
  body = Warmed(body, temperature, glass ? 0.8 : 0.6);
  double wall = 0.004, fill = height * b.Uniform(0.3, 0.8);
  if (label == kBottle) {
    const double r = radius;
    b.Part(MakeLathe({{0, 0},
                      {r, 0},
                      {r, 0.6 * height},
                      {0.4 * r, 0.8 * height},
                      {0.35 * r, height},
                      {0, height}},
                     24),
           pose, body, label, id);
    wall = 0.6 * r;  // Contents drawn inside the body only (hidden by an opaque bottle).
    fill = 0.55 * height;
  } else {
    wall = label == kMug ? 0.006 : 0.003;
    b.Part(MakeCup(radius, height, wall, 24), pose, body, label, id);
  }
  if (label == kMug) {
    b.Part(MakeTorus(0.028, 0.007, 16, 8),
           pose * Pose({radius + 0.015, 0, height / 2}, kPi / 2, 0, 0), body, label, id);
  }
  Material liquid = internal::Matte(
      label == kMug ? Eigen::Vector3f(0.25f, 0.15f, 0.08f) : b.Color(0.3f, 0.9f), 0.3f);
  liquid.transparent = label != kMug && b.Chance(0.5);
  liquid.temperature = temperature;
  b.Part(MakeCylinder(std::max(radius - wall - 0.001, 0.005), fill, 20), pose * Pose({0, 0, wall}),
         liquid, label, id);
}

void AddObject(Builder& b, const TabletopOptions& o, Table& t, int32_t table) {
  const int32_t kinds[] = {kBox, kPlate, kGlass, kMug, kBottle, kSilverware};
  const int32_t label = kinds[b.Int(0, 5)];
  const double yaw = b.Uniform(-kPi, kPi);
  Eigen::Vector2d at;
  if (label == kBox) {
    const Eigen::Vector3d size(b.Uniform(0.06, 0.2), b.Uniform(0.04, 0.12), b.Uniform(0.06, 0.3));
    if (!Place(b, t, size.head<2>().norm() / 2, o.touching_probability, &at)) return;
    const Eigen::Isometry3d pose = Pose({at.x(), at.y(), t.height}, yaw);
    const int32_t id = b.Object(label, pose, {0, 0, size.z() / 2},
                                size + Eigen::Vector3d::Constant(0.01), "", table);
    Material m = internal::Matte(b.Color(), static_cast<float>(b.Uniform(0.3, 0.8)));
    if (b.Chance(0.5)) m.texture = {Texture::Kind::kStripes, b.Color(), 0.03};
    b.Part(MakeBox(size), pose * Pose({0, 0, size.z() / 2}), m, label, id);
  } else if (label == kPlate) {
    const double r = b.Uniform(0.09, 0.13);
    if (!Place(b, t, r, o.touching_probability, &at)) return;
    const Eigen::Isometry3d pose = Pose({at.x(), at.y(), t.height}, yaw);
    const int32_t id =
        b.Object(label, pose, {0, 0, 0.01}, {2 * r + 0.01, 2 * r + 0.01, 0.03}, "", table);
    b.Part(MakeCone(0.6 * r, r, 0.02, 32), pose, internal::Matte({0.92f, 0.92f, 0.9f}, 0.8f), label,
           id);
  } else if (label == kSilverware) {
    const char* names[] = {"knife", "fork", "spoon"};
    const std::string kind = names[b.Int(0, 2)];
    if (!Place(b, t, 0.1, o.touching_probability, &at)) return;
    const Eigen::Isometry3d pose = Pose({at.x(), at.y(), t.height}, yaw);
    const int32_t id = b.Object(label, pose, {0, 0, 0.005}, {0.21, 0.045, 0.02}, kind, table);
    b.Part(MakeBox({0.13, 0.015, 0.004}), pose * Pose({-0.03, 0, 0.003}), internal::Metal(), label,
           id);
    const Mesh head = kind == "spoon" ? MakeSphere(0.02, 12).Scaled({1.3, 0.9, 0.2})
                                      : MakeBox({0.07, kind == "fork" ? 0.025 : 0.018, 0.003});
    b.Part(head, pose * Pose({0.065, 0, 0.004}), internal::Metal(), label, id);
  } else {
    const double r = label == kBottle ? b.Uniform(0.03, 0.045) : b.Uniform(0.03, 0.045);
    const double h = label == kBottle ? b.Uniform(0.22, 0.32)
                     : label == kMug  ? b.Uniform(0.08, 0.1)
                                      : b.Uniform(0.09, 0.15);
    if (!Place(b, t, r + (label == kMug ? 0.03 : 0.0), o.touching_probability, &at)) return;
    AddVessel(b, o, label, Pose({at.x(), at.y(), t.height}, yaw), r, h, table);
  }
}

int32_t AddTable(Builder& b, const Table& t) {
  const int32_t id =
      b.Object(kTable, Pose({0, 0, 0}), {0, 0, t.height / 2}, {t.length, t.depth, t.height});
  Material top = internal::Matte(b.Color(0.4f, 0.8f), static_cast<float>(b.Uniform(0.4, 0.7)));
  if (b.Chance(0.5)) top.texture = {Texture::Kind::kStripes, top.color * 0.85f, 0.02};
  b.Part(MakeBox({t.length, t.depth, 0.03}), Pose({0, 0, t.height - 0.015}), top, kTable, id);
  for (int i = 0; i < 4; ++i) {
    const double x = (i & 1 ? 1 : -1) * (t.length / 2 - 0.05),
                 y = (i & 2 ? 1 : -1) * (t.depth / 2 - 0.05);
    b.Part(MakeBox({0.04, 0.04, t.height - 0.03}), Pose({x, y, (t.height - 0.03) / 2}), top, kTable,
           id);
  }
  return id;
}

}  // namespace

absl::StatusOr<Scene> MakeTabletop(const TabletopOptions& o, uint64_t seed) {
  if (o.objects < 1 || o.objects > 30)
    return absl::InvalidArgumentError("tabletop objects must be in [1, 30]");
  if (!(o.hot_probability >= 0 && o.cold_probability >= 0 &&
        o.hot_probability + o.cold_probability <= 1)) {
    return absl::InvalidArgumentError(
        "tabletop hot_probability + cold_probability must be in [0, 1]");
  }
  if (!(o.touching_probability >= 0 && o.touching_probability <= 1)) {
    return absl::InvalidArgumentError("tabletop touching_probability must be in [0, 1]");
  }
  if (!(o.view_distance >= 0.5 && o.view_distance <= 4)) {
    return absl::InvalidArgumentError("tabletop view_distance must be in [0.5, 4] metres");
  }
  Builder b("tabletop", seed);
  b.scene().classes = {{kTable, "table"}, {kFloor, "floor"},   {kWall, "wall"},
                       {kBox, "box"},     {kPlate, "plate"},   {kGlass, "glass"},
                       {kMug, "mug"},     {kBottle, "bottle"}, {kSilverware, "silverware"}};
  b.scene().ambient_temperature = kRoom;
  Table t{b.Uniform(0.72, 0.78), b.Uniform(1.0, 1.4), b.Uniform(0.7, 0.9), {}};
  const int32_t table = AddTable(b, t);
  for (int i = 0; i < o.objects; ++i) AddObject(b, o, t, table);
  Material floor = internal::Matte({0.5f, 0.45f, 0.4f}, 0.4f);
  floor.texture = {Texture::Kind::kChecker, {0.4f, 0.36f, 0.32f}, 0.3};
  b.Part(MakePlane({8, 8}), Pose({0, 0, 0}), floor, kFloor);
  b.Part(MakeBox({8, 0.1, 3}), Pose({0, t.depth / 2 + b.Uniform(0.3, 1.5), 1.5}),
         internal::Matte(b.Color(0.6f, 0.9f), 0.7f), kWall);
  const double azimuth = b.Uniform(-0.4, 0.4), elevation = b.Uniform(35, 50) * kPi / 180;
  const Eigen::Vector3d centre(b.Uniform(-0.1, 0.1), b.Uniform(-0.05, 0.05), t.height);
  const Eigen::Vector3d eye =
      centre + o.view_distance * Eigen::Vector3d(std::sin(azimuth) * std::cos(elevation),
                                                 -std::cos(azimuth) * std::cos(elevation),
                                                 std::sin(elevation));
  b.scene().camera_pose = internal::LookAt(eye, centre);
  b.scene().laser_pose = internal::LaserFacing(eye, centre, -elevation);
  return b.Take();
}

}  // namespace percept::sim
