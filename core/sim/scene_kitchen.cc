// The kitchen family (scenes.h): a room whose back wall (y = depth / 2)
// carries a row of 60 cm floor units - cupboards, drawer stacks, an oven
// with knobs, a dishwasher - under a counter, a fridge at one end, wall
// cupboards above, shelves on a side wall and a table. Fronts face -y;
// "left" and "right" hinge sides are as seen from the front (right = +x).
#include <cmath>
#include <numbers>

#include "core/sim/labels.h"
#include "core/sim/scene_builder.h"
#include "core/sim/scenes.h"

namespace percept::sim {
namespace {

using namespace labels::kitchen;
using internal::Builder;
using internal::Pose;

constexpr double kPi = std::numbers::pi;
constexpr double kUnit = 0.6, kCarcassDepth = 0.58, kFrontThickness = 0.02;

struct Room {
  double width, depth, height;
  Material front, carcass, metal;
};

// A front panel: x0..x1 along the row, z0..z1 up, on the carcass line at y.
struct Front {
  double x0, x1, z0, z1, y;
  Eigen::Vector3d Centre() const { return {(x0 + x1) / 2, y - kFrontThickness / 2, (z0 + z1) / 2}; }
};

int32_t AddFront(Builder& b, const Room& r, const Front& f, int32_t label,
                 const std::string& kind) {
  const Eigen::Vector3d size(f.x1 - f.x0 - 0.004, kFrontThickness, f.z1 - f.z0 - 0.004);
  const int32_t id =
      b.Object(label, Pose(f.Centre()), {0, 0, 0}, size + Eigen::Vector3d::Constant(0.01), kind);
  b.Part(MakeBox(size), Pose(f.Centre()),
         label == kOven || label == kFridge || label == kDishwasher ? r.metal : r.front, label, id);
  return id;
}

void AddHandle(Builder& b, const Room& r, const Front& f, int32_t parent,
               const Eigen::Vector3d& centre, bool vertical, double length) {
  const Eigen::Vector3d axis = vertical ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d at = centre - Eigen::Vector3d(0, kFrontThickness + 0.035, 0);
  const int32_t id = b.Object(kHandle, Pose(at), {0, 0.0175, 0},
                              vertical ? Eigen::Vector3d(0.03, 0.05, length + 0.02)
                                       : Eigen::Vector3d(length + 0.02, 0.05, 0.03),
                              vertical ? "vertical" : "horizontal", parent);
  const Eigen::Isometry3d bar =
      vertical ? Pose(at - axis * length / 2) : Pose(at - axis * length / 2, 0, kPi / 2, 0);
  b.Part(MakeCylinder(0.008, length, 12), bar, r.metal, kHandle, id);
  for (double s : {-0.4, 0.4}) {
    b.Part(MakeCylinder(0.005, 0.035, 8), Pose(at + s * length * axis, -kPi / 2, 0, 0), r.metal,
           kHandle, id);
  }
  b.scene().fixtures.push_back({Fixture::Kind::kHandle, id, parent, at, axis, length});
}

void AddKnob(Builder& b, const Room& r, int32_t parent, const Eigen::Vector3d& on_front) {
  const Eigen::Vector3d at = on_front - Eigen::Vector3d(0, kFrontThickness + 0.0125, 0);
  const int32_t id = b.Object(kKnob, Pose(at), {0, 0, 0}, {0.045, 0.035, 0.045}, "", parent);
  b.Part(MakeCylinder(0.02, 0.025, 16),
         Pose(on_front - Eigen::Vector3d(0, kFrontThickness, 0), kPi / 2, 0, 0), r.metal, kKnob,
         id);
  b.scene().fixtures.push_back(
      {Fixture::Kind::kKnob, id, parent, at, -Eigen::Vector3d::UnitY(), 0.04});
}

void AddHinge(Builder& b, int32_t door, const Front& f, const std::string& side) {
  Hinge h{door, side, {f.x0, f.y, (f.z0 + f.z1) / 2}, Eigen::Vector3d::UnitZ()};
  if (side == "right") h.point.x() = f.x1;
  if (side == "bottom" || side == "top") {
    h.point = {(f.x0 + f.x1) / 2, f.y, side == "bottom" ? f.z0 : f.z1};
    h.axis = Eigen::Vector3d::UnitX();
  }
  b.scene().hinges.push_back(h);
}

// A door with a vertical handle on a random side and its hinge on the other.
void AddDoor(Builder& b, const Room& r, const Front& f, int32_t label, double handle_z) {
  const bool hinge_left = b.Chance(0.5);
  const int32_t id = AddFront(b, r, f, label, hinge_left ? "hinge_left" : "hinge_right");
  const double x = hinge_left ? f.x1 - 0.05 : f.x0 + 0.05;
  AddHandle(b, r, f, id, {x, f.y, handle_z}, true, label == kFridge ? 0.4 : b.Uniform(0.1, 0.2));
  AddHinge(b, id, f, hinge_left ? "left" : "right");
}

void AddFloorUnit(Builder& b, const Room& r, double x0, int type) {
  const double y = r.depth / 2 - kCarcassDepth, top = 0.86, plinth = 0.1;
  b.Part(MakeBox({kUnit, kCarcassDepth, top - plinth}),
         Pose({x0 + kUnit / 2, y + kCarcassDepth / 2, plinth + (top - plinth) / 2}), r.carcass,
         kSide);
  b.Part(MakeBox({kUnit, kCarcassDepth - 0.05, plinth}),
         Pose({x0 + kUnit / 2, y + kCarcassDepth / 2 + 0.025, plinth / 2}), r.carcass, kSide);
  const Front whole{x0, x0 + kUnit, plinth, top, y};
  if (type == 0) {
    AddDoor(b, r, whole, kCupboard, top - 0.12);
  } else if (type == 1) {
    const int n = b.Int(2, 4);
    for (int i = 0; i < n; ++i) {
      const Front f{x0, x0 + kUnit, plinth + (top - plinth) * i / n,
                    plinth + (top - plinth) * (i + 1) / n, y};
      const int32_t id = AddFront(b, r, f, kDrawer, "");
      AddHandle(b, r, f, id, {x0 + kUnit / 2, y, f.z1 - 0.05}, false, b.Uniform(0.12, 0.3));
    }
  } else {
    const bool oven = type == 2;
    const Front door{x0, x0 + kUnit, plinth, oven ? top - 0.14 : top, y};
    const int32_t id = AddFront(b, r, door, oven ? kOven : kDishwasher, "");
    AddHandle(b, r, door, id, {x0 + kUnit / 2, y, door.z1 - 0.05}, false, 0.45);
    AddHinge(b, id, door, "bottom");
    if (oven) {
      const Front panel{x0, x0 + kUnit, top - 0.14, top, y};
      const int32_t control = AddFront(b, r, panel, kOven, "control_panel");
      b.scene().objects.back().parent = id;
      for (int k = 0; k < 4; ++k) AddKnob(b, r, control, {x0 + 0.12 + k * 0.12, y, top - 0.07});
    }
  }
}

void AddFridge(Builder& b, const Room& r, double x0) {
  const double y = r.depth / 2 - kCarcassDepth - 0.05, h = b.Uniform(1.7, 1.9);
  b.Part(MakeBox({kUnit, kCarcassDepth + 0.05, h}),
         Pose({x0 + kUnit / 2, y + (kCarcassDepth + 0.05) / 2, h / 2}), r.carcass, kSide);
  AddDoor(b, r, {x0, x0 + kUnit, 0.02, h, y}, kFridge, 1.1);
}

void AddWallCupboards(Builder& b, const Room& r, double x0, int units) {
  const double depth = 0.35, z0 = 1.45, z1 = 2.15, y = r.depth / 2 - depth;
  for (int i = 0; i < units; ++i) {
    const double x = x0 + i * kUnit;
    b.Part(MakeBox({kUnit, depth, z1 - z0}), Pose({x + kUnit / 2, y + depth / 2, (z0 + z1) / 2}),
           r.carcass, kSide);
    AddDoor(b, r, {x, x + kUnit, z0, z1, y}, kCupboard, z0 + 0.1);
  }
}

void AddRoomShell(Builder& b, const Room& r) {
  Material floor = internal::Matte({0.55f, 0.5f, 0.45f}, 0.4f);
  floor.texture = {Texture::Kind::kChecker, {0.4f, 0.38f, 0.35f}, 0.3};
  b.Part(MakePlane({r.width, r.depth}), Pose({0, 0, 0}), floor, kFloor);
  b.Part(MakePlane({r.width, r.depth}), Pose({0, 0, r.height}),
         internal::Matte({0.9f, 0.9f, 0.9f}, 0.8f), kCeiling);
  const Material paint = internal::Matte(b.Color(0.6f, 0.95f), 0.7f);
  b.Part(MakeBox({r.width, 0.1, r.height}), Pose({0, r.depth / 2 + 0.05, r.height / 2}), paint,
         kWall);
  b.Part(MakeBox({r.width, 0.1, r.height}), Pose({0, -r.depth / 2 - 0.05, r.height / 2}), paint,
         kWall);
  for (double s : {-1.0, 1.0}) {
    b.Part(MakeBox({0.1, r.depth, r.height}), Pose({s * (r.width / 2 + 0.05), 0, r.height / 2}),
           paint, kWall);
  }
}

void AddFurnitureTops(Builder& b, const Room& r, double x0, int units, const KitchenOptions& o) {
  const Material top = internal::Matte(b.Color(0.2f, 0.8f), 0.5f);
  const double len = units * kUnit;
  const Eigen::Isometry3d counter = Pose({x0 + len / 2, r.depth / 2 - 0.31, 0.88});
  b.Part(MakeBox({len, 0.62, 0.04}), counter, top, kCounter,
         b.Object(kCounter, counter, {0, 0, 0}, {len, 0.62, 0.04}));
  const double sx = -r.width / 2 + 0.16;
  for (int i = 0, shelves = b.Int(2, 3); i < shelves; ++i) {
    const Eigen::Isometry3d shelf = Pose({sx, b.Uniform(-0.6, 0.2), 1.0 + 0.4 * i});
    b.Part(MakeBox({0.3, 0.9, 0.025}), shelf, top, kShelf,
           b.Object(kShelf, shelf, {0, 0, 0}, {0.3, 0.9, 0.025}));
  }
  if (!o.table) return;
  const Eigen::Vector3d size(b.Uniform(0.8, 1.2), b.Uniform(0.6, 0.8), 0.74);
  const Eigen::Isometry3d table =
      Pose({b.Uniform(-0.5, 0.5), b.Uniform(-0.6, -0.2), 0}, b.Uniform(-0.2, 0.2));
  const int32_t id = b.Object(kTable, table, {0, 0, size.z() / 2}, size);
  b.Part(MakeBox({size.x(), size.y(), 0.03}), table * Pose({0, 0, size.z() - 0.015}), top, kTable,
         id);
  for (int i = 0; i < 4; ++i) {
    const double x = (i & 1 ? 1 : -1) * (size.x() / 2 - 0.04),
                 y = (i & 2 ? 1 : -1) * (size.y() / 2 - 0.04);
    b.Part(MakeBox({0.04, 0.04, size.z() - 0.03}), table * Pose({x, y, (size.z() - 0.03) / 2}), top,
           kTable, id);
  }
}

}  // namespace

absl::StatusOr<Scene> MakeKitchen(const KitchenOptions& o, uint64_t seed) {
  if (o.units < 2 || o.units > 10)
    return absl::InvalidArgumentError("kitchen units must be in [2, 10]");
  Builder b("kitchen", seed);
  b.scene().classes = {{kFloor, "floor"},           {kCeiling, "ceiling"}, {kWall, "wall"},
                       {kTable, "table"},           {kCounter, "counter"}, {kShelf, "shelf"},
                       {kCupboard, "cupboard"},     {kDrawer, "drawer"},   {kOven, "oven"},
                       {kDishwasher, "dishwasher"}, {kFridge, "fridge"},   {kSide, "side"},
                       {kHandle, "handle"},         {kKnob, "knob"}};
  Room r{(o.units + 1) * kUnit + b.Uniform(1.0, 2.0),
         b.Uniform(3.5, 4.5),
         b.Uniform(2.5, 2.8),
         {},
         {},
         internal::Metal()};
  r.front = internal::Matte(b.Color(0.3f, 0.95f), static_cast<float>(b.Uniform(0.4, 0.8)));
  r.carcass = internal::Matte(r.front.color * 0.9f, r.front.reflectance);
  r.metal.specular = false;  // Brushed steel fronts: bright, diffuse enough to scan.
  r.metal.reflectance = 0.55f;
  AddRoomShell(b, r);
  const double x0 = -(o.units + 1) * kUnit / 2;
  const bool fridge_left = b.Chance(0.5);
  AddFridge(b, r, fridge_left ? x0 : x0 + o.units * kUnit);
  const double row = fridge_left ? x0 + kUnit : x0;
  std::vector<int> types(o.units);
  for (int& t : types) t = b.Chance(0.5) ? 0 : 1;
  types[b.Int(0, o.units - 1)] = 2;
  for (int i = 0; i < o.units; ++i) {
    if (types[i] != 2 && b.Chance(0.15)) types[i] = 3;
    AddFloorUnit(b, r, row + i * kUnit, types[i]);
  }
  if (o.wall_cupboards) AddWallCupboards(b, r, row, o.units);
  AddFurnitureTops(b, r, row, o.units, o);
  const Eigen::Vector3d eye(b.Uniform(-0.3, 0.3), -r.depth / 2 + b.Uniform(0.6, 1.0),
                            b.Uniform(1.1, 1.4));
  b.scene().laser_pose = internal::LaserFacing(eye, {eye.x(), r.depth / 2, eye.z()}, 0);
  b.scene().camera_pose = internal::LookAt(eye, {eye.x(), r.depth / 2 - 0.6, 0.9});
  return b.Take();
}

}  // namespace percept::sim
