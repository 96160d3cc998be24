// The room family (scenes.h): a rectangular room with a textured floor,
// furniture against the walls and objects on the floor, on furniture and
// stacked on each other, seen by an RGB-D camera at robot height.
#include <cmath>
#include <numbers>

#include "core/sim/labels.h"
#include "core/sim/scene_builder.h"
#include "core/sim/scenes.h"

namespace percept::sim {
namespace {

using namespace labels::room;
using internal::Builder;
using internal::Pose;

constexpr double kPi = std::numbers::pi;

struct Support {
  Eigen::Vector3d centre;  // Top surface centre.
  Eigen::Vector2d size;
  int32_t instance;
};

// An object standing on `s` (the floor has instance 0). Returns its top as a support.
Support AddItem(Builder& b, const Support& s) {
  const int shape = b.Int(0, 2);
  const double yaw = b.Uniform(-kPi, kPi);
  Eigen::Vector3d size(b.Uniform(0.1, 0.5), b.Uniform(0.1, 0.4), b.Uniform(0.08, 0.45));
  if (shape != 0) size.y() = size.x() = std::min(size.x(), 0.35);
  size.head<2>() = size.head<2>().cwiseMin(s.size * 0.8);
  const Eigen::Vector3d at =
      s.centre + Eigen::Vector3d(b.Uniform(-0.5, 0.5) * (s.size.x() - size.x()),
                                 b.Uniform(-0.5, 0.5) * (s.size.y() - size.y()), 0);
  const Eigen::Isometry3d pose = Pose(at, yaw);
  const char* kinds[] = {"box", "cylinder", "ball"};
  const int32_t id = b.Object(kObject, pose, {0, 0, size.z() / 2},
                              size + Eigen::Vector3d::Constant(0.01), kinds[shape], s.instance);
  Material m = internal::Matte(b.Color(), static_cast<float>(b.Uniform(0.2, 0.8)));
  if (b.Chance(0.3)) m.texture = {Texture::Kind::kStripes, b.Color(), 0.05};
  if (shape == 0) b.Part(MakeBox(size), pose * Pose({0, 0, size.z() / 2}), m, kObject, id);
  if (shape == 1) b.Part(MakeCylinder(size.x() / 2, size.z(), 24), pose, m, kObject, id);
  if (shape == 2) {
    size.z() = size.x();
    b.scene().objects.back().box_size.z() = size.z() + 0.01;
    b.scene().objects.back().box_center.z() = size.z() / 2;
    b.Part(MakeSphere(size.x() / 2, 24), pose * Pose({0, 0, size.x() / 2}), m, kObject, id);
  }
  return {at + Eigen::Vector3d(0, 0, size.z()), size.head<2>(), id};
}

Support AddFurniture(Builder& b, const Eigen::Vector3d& at, double yaw) {
  const bool shelf = b.Chance(0.4);
  const Eigen::Vector3d size(b.Uniform(0.8, 1.6), shelf ? 0.4 : b.Uniform(0.6, 0.9),
                             shelf ? b.Uniform(0.8, 1.4) : 0.74);
  const Eigen::Isometry3d pose = Pose(at, yaw);
  const int32_t id =
      b.Object(kFurniture, pose, {0, 0, size.z() / 2}, size, shelf ? "shelf" : "table");
  const Material wood = internal::Matte(b.Color(0.3f, 0.7f), 0.5f);
  b.Part(MakeBox({size.x(), size.y(), 0.03}), pose * Pose({0, 0, size.z() - 0.015}), wood,
         kFurniture, id);
  for (int i = 0; i < 4; ++i) {
    const double x = (i & 1 ? 1 : -1) * (size.x() / 2 - 0.03),
                 y = (i & 2 ? 1 : -1) * (size.y() / 2 - 0.03);
    b.Part(MakeBox({0.04, 0.04, size.z() - 0.03}), pose * Pose({x, y, (size.z() - 0.03) / 2}), wood,
           kFurniture, id);
  }
  if (shelf)
    b.Part(MakeBox({size.x(), size.y(), 0.02}), pose * Pose({0, 0, size.z() / 2}), wood, kFurniture,
           id);
  return {at + Eigen::Vector3d(0, 0, size.z()), {size.x(), size.y()}, id};
}

Material Ground(Builder& b, int kind) {
  Material m = internal::Matte(b.Color(0.3f, 0.7f), static_cast<float>(b.Uniform(0.2, 0.6)));
  const Texture::Kind textures[] = {Texture::Kind::kNoise, Texture::Kind::kChecker,
                                    Texture::Kind::kGrid};
  const double scales[] = {0.02, b.Uniform(0.2, 0.5), b.Uniform(0.1, 0.3)};
  m.texture = {textures[kind], m.color * static_cast<float>(b.Uniform(0.5, 0.8)), scales[kind]};
  return m;
}

}  // namespace

absl::StatusOr<Scene> MakeRoom(const RoomOptions& o, uint64_t seed) {
  if (o.objects < 0 || o.objects > 40)
    return absl::InvalidArgumentError("room objects must be in [0, 40]");
  if (!(o.stacked_probability >= 0 && o.stacked_probability <= 1)) {
    return absl::InvalidArgumentError("room stacked_probability must be in [0, 1]");
  }
  if (o.ground < -1 || o.ground > 2)
    return absl::InvalidArgumentError("room ground must be -1, 0, 1 or 2");
  Builder b("room", seed);
  b.scene().classes = {
      {kWall, "wall"}, {kGround, "ground"}, {kObject, "object"}, {kFurniture, "furniture"}};
  const double w = b.Uniform(3.5, 5), d = b.Uniform(3.5, 4.5), h = 2.6;
  const int ground = o.ground >= 0 ? o.ground : b.Int(0, 2);
  b.Part(MakePlane({w, d}), Pose({0, 0, 0}), Ground(b, ground), kGround);
  for (int side = 0; side < 4; ++side) {
    const bool along_x = side < 2;
    const double offset = (side % 2 ? 1 : -1) * ((along_x ? d : w) / 2 + 0.05);
    Material paint = internal::Matte(b.Color(0.5f, 0.95f), static_cast<float>(b.Uniform(0.5, 0.8)));
    if (b.Chance(0.25)) paint.texture = {Texture::Kind::kStripes, paint.color * 0.8f, 0.3};
    b.Part(MakeBox(along_x ? Eigen::Vector3d(w + 0.2, 0.1, h) : Eigen::Vector3d(0.1, d + 0.2, h)),
           Pose(along_x ? Eigen::Vector3d(0, offset, h / 2) : Eigen::Vector3d(offset, 0, h / 2)),
           paint, kWall);
  }
  std::vector<Support> supports = {{{0, 0.3, 0}, {w - 1.5, d - 2.0}, 0}};
  for (int f = 0, n = b.Int(1, 3); f < n; ++f) {
    const double x = b.Uniform(-w / 2 + 1, w / 2 - 1);
    supports.push_back(AddFurniture(b, {x, d / 2 - 0.55, 0}, b.Uniform(-0.1, 0.1)));
  }
  for (int i = 0; i < o.objects; ++i) {
    const Support& s =
        supports[b.Chance(0.6) ? 0 : b.Int(1, static_cast<int>(supports.size()) - 1)];
    Support top = AddItem(b, s);
    if (b.Chance(o.stacked_probability) && b.scene().objects.back().kind == "box") AddItem(b, top);
  }
  const Eigen::Vector3d eye(b.Uniform(-0.5, 0.5), -d / 2 + b.Uniform(0.4, 0.9),
                            b.Uniform(0.8, 1.2));
  b.scene().camera_pose =
      internal::LookAt(eye, {b.Uniform(-0.8, 0.8), b.Uniform(0.5, 1.5), b.Uniform(0.2, 0.6)});
  b.scene().laser_pose = internal::LaserFacing(eye, {0, d / 2, eye.z()}, 0);
  return b.Take();
}

}  // namespace percept::sim
