// The facade family (scenes.h): a wall in the plane y = 0 facing the street
// (y < 0), windows as niches closed behind the glass so that everything seen
// through a window stays inside its box, a pitched roof with roof windows,
// an eaves gutter with down pipes, trees as point clouds of leaves.
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "core/sim/labels.h"
#include "core/sim/scene_builder.h"
#include "core/sim/scenes.h"

namespace percept::sim {
namespace {

using namespace labels::facade;
using internal::Builder;
using internal::Pose;

constexpr double kPi = std::numbers::pi;
constexpr double kFloorHeight = 3.2;

struct WindowKind {
  const char* name;
  double width, height, sill;  // Metres; sill above the floor level.
};
constexpr WindowKind kKinds[] = {
    {"single", 1.0, 1.4, 0.9}, {"double", 1.8, 1.4, 0.9}, {"tall", 0.9, 2.1, 0.3}};

// A window in `frame` (world <- window: x right, y into the building, z up;
// origin at the opening's centre on the outer surface): reveals closing a
// niche of depth `depth`, a frame at `recess` with glass, a curtain behind.
void AddWindow(Builder& b, const Eigen::Isometry3d& frame, double w, double h, double recess,
               double depth, const std::string& kind, int32_t parent) {
  const int32_t id =
      b.Object(kWindow, frame, {0, depth / 2, 0}, {w + 0.03, depth + 0.03, h + 0.03}, kind, parent);
  const Material reveal = internal::Matte({0.75f, 0.72f, 0.68f}, 0.55f);
  const Material frame_material = internal::Matte(
      b.Chance(0.5) ? Eigen::Vector3f(0.92f, 0.92f, 0.9f) : Eigen::Vector3f(0.35f, 0.22f, 0.12f),
      0.7f);
  const auto part = [&](const Eigen::Vector3d& size, const Eigen::Vector3d& at, const Material& m) {
    b.Part(MakeBox(size), frame * Pose(at), m, kWindow, id);
  };
  part({0.01, depth, h}, {-w / 2, depth / 2, 0}, reveal);
  part({0.01, depth, h}, {w / 2, depth / 2, 0}, reveal);
  part({w, depth, 0.01}, {0, depth / 2, -h / 2}, reveal);
  part({w, depth, 0.01}, {0, depth / 2, h / 2}, reveal);
  part({w, 0.01, h}, {0, depth, 0}, internal::Matte(b.Color(0.1f, 0.5f), 0.3f));
  const double bar = 0.06;
  part({w, bar, bar}, {0, recess, h / 2 - bar / 2}, frame_material);
  part({w, bar, bar}, {0, recess, -h / 2 + bar / 2}, frame_material);
  part({bar, bar, h}, {-w / 2 + bar / 2, recess, 0}, frame_material);
  part({bar, bar, h}, {w / 2 - bar / 2, recess, 0}, frame_material);
  if (kind == "double") part({bar, bar, h}, {0, recess, 0}, frame_material);
  if (kind == "tall") part({w, bar, bar}, {0, recess, h * 0.2}, frame_material);
  const Mesh pane = MakePlane({w, h}).Transformed(Pose({0, recess, 0}, kPi / 2, 0, 0));
  b.Part(pane, frame, internal::Glass(), kWindow, id);
}

// Wall openings and windows of every floor; returns the openings (wall panel frame).
std::vector<Eigen::AlignedBox2d> AddFacadeWindows(Builder& b, const FacadeOptions& o,
                                                  int32_t wall) {
  std::vector<Eigen::AlignedBox2d> holes;
  const double wall_height = o.floors * kFloorHeight;
  for (int f = 0; f < o.floors; ++f) {
    const WindowKind& k =
        kKinds[f == 0 && o.window_kinds >= 3 ? 2 : b.Int(0, std::min(o.window_kinds, 2) - 1)];
    const double w = k.width * b.Uniform(0.9, 1.1), h = k.height * b.Uniform(0.95, 1.05);
    const double pitch = w + b.Uniform(1.0, 2.0);
    const int n = static_cast<int>((o.width - 1.0) / pitch);
    const double z = f * kFloorHeight + k.sill + h / 2;
    for (int i = 0; i < n; ++i) {
      const double x = (i - (n - 1) / 2.0) * pitch;
      holes.emplace_back(Eigen::Vector2d(x - w / 2, z - h / 2 - wall_height / 2),
                         Eigen::Vector2d(x + w / 2, z + h / 2 - wall_height / 2));
      AddWindow(b, Pose({x, 0, z}), w, h, 0.12, 0.7, k.name, wall);
    }
  }
  return holes;
}

void AddRoof(Builder& b, const FacadeOptions& o, double eaves, double slope) {
  const double length = b.Uniform(3.5, 5.0), overhang = 0.4;
  const Eigen::Isometry3d frame =
      Pose({0, -overhang, eaves}, slope, 0, 0) * Pose({0, length / 2, 0});
  std::vector<Eigen::AlignedBox2d> holes;
  const int32_t roof = b.Object(kRoof, frame, {0, 0, 0}, {o.width, length, 0.1});
  if (o.roof_windows) {
    const double w = b.Uniform(0.7, 0.9), h = b.Uniform(0.9, 1.2), pitch = w + b.Uniform(2.0, 4.0);
    const int n = static_cast<int>((o.width - 2.0) / pitch);
    for (int i = 0; i < n; ++i) {
      const double x = (i - (n - 1) / 2.0) * pitch, y = b.Uniform(-0.2, 0.3) * length;
      holes.emplace_back(Eigen::Vector2d(x - w / 2, y - h / 2),
                         Eigen::Vector2d(x + w / 2, y + h / 2));
      // Window frame: x along the roof, z up the slope, y into the building.
      AddWindow(b, frame * Pose({x, y, 0}, -kPi / 2, 0, 0), w, h, 0.05, 0.4, "roof", roof);
    }
  }
  b.Part(internal::PanelWithHoles({o.width, length}, holes), frame,
         internal::Matte({0.45f, 0.18f, 0.12f}, 0.25f), kRoof, roof);
}

void AddGutter(Builder& b, const FacadeOptions& o, double eaves) {
  const int32_t id =
      b.Object(kGutter, Pose({0, -0.3, eaves / 2}), {0, 0, 0}, {o.width + 0.2, 0.6, eaves + 0.2});
  const Material m = internal::Matte({0.55f, 0.55f, 0.58f}, 0.5f);
  b.Part(MakeCylinder(0.06, o.width, 16), Pose({-o.width / 2, -0.48, eaves - 0.04}, 0, kPi / 2, 0),
         m, kGutter, id);
  for (double x : {-o.width / 2 + 0.4, o.width / 2 - 0.4}) {
    b.Part(MakeCylinder(0.045, eaves - 0.05, 12), Pose({x, -0.1, 0}), m, kGutter, id);
    b.Part(MakeBox({0.06, 0.4, 0.06}), Pose({x, -0.3, eaves - 0.08}), m, kGutter, id);
  }
}

void AddTree(Builder& b, const Eigen::Vector3d& base) {
  const double trunk = b.Uniform(1.8, 3.2), radius = b.Uniform(1.2, 2.2);
  const double crown_h = radius * b.Uniform(1.0, 1.5);
  const int32_t id = b.Object(kTree, Pose(base), {0, 0, (trunk + 2 * crown_h) / 2},
                              {2 * radius + 0.2, 2 * radius + 0.2, trunk + 2 * crown_h + 0.1});
  b.Part(MakeCone(b.Uniform(0.12, 0.2), 0.08, trunk + crown_h, 12), Pose(base),
         internal::Matte({0.35f, 0.25f, 0.15f}, 0.3f), kTree, id);
  std::vector<Eigen::Vector3f> leaves;
  const double volume = 4.0 / 3 * kPi * radius * radius * crown_h;
  for (int i = 0, n = static_cast<int>(60 * volume); i < n; ++i) {
    Eigen::Vector3d d(b.Uniform(-1, 1), b.Uniform(-1, 1), b.Uniform(-1, 1));
    if (d.squaredNorm() > 1) continue;
    leaves.emplace_back(
        (Eigen::Vector3d(radius * d.x(), radius * d.y(), trunk + crown_h * (1 + d.z())))
            .cast<float>());
  }
  Material leaf = internal::Matte({0.2f, 0.45f, 0.15f}, 0.35f);
  b.scene().AddPoints(leaves, 0.06f, Pose(base), Surface{leaf, kTree, id});
}

}  // namespace

absl::StatusOr<Scene> MakeFacade(const FacadeOptions& o, uint64_t seed) {
  if (!(o.width >= 6 && o.width <= 100))
    return absl::InvalidArgumentError("facade width must be in [6, 100]");
  if (o.floors < 1 || o.floors > 8)
    return absl::InvalidArgumentError("facade floors must be in [1, 8]");
  if (o.window_kinds < 1 || o.window_kinds > 3) {
    return absl::InvalidArgumentError("facade window_kinds must be in [1, 3]");
  }
  if (o.trees < 0 || o.trees > 20)
    return absl::InvalidArgumentError("facade trees must be in [0, 20]");
  if (!(o.standoff > 2)) return absl::InvalidArgumentError("facade standoff must be > 2 metres");
  Builder b("facade", seed);
  b.scene().classes = {{kWall, "wall"}, {kWindow, "window"}, {kGutter, "gutter"},
                       {kTree, "tree"}, {kGround, "ground"}, {kRoof, "roof"}};
  const double slope = b.Uniform(30, 45) * kPi / 180;
  const double eaves = o.floors * kFloorHeight, wall_height = eaves + 0.4 * std::tan(slope);
  const int32_t wall =
      b.Object(kWall, Pose({0, 0.15, wall_height / 2}), {0, 0, 0}, {o.width, 0.3, wall_height});
  const std::vector<Eigen::AlignedBox2d> holes = AddFacadeWindows(b, o, wall);
  // The panel frame: x along the wall, y up, normal towards the street.
  const Eigen::Isometry3d wall_frame = Pose({0, 0, wall_height / 2}, kPi / 2, 0, 0);
  std::vector<Eigen::AlignedBox2d> shifted = holes;
  for (auto& h : shifted) h.translate(Eigen::Vector2d(0, (eaves - wall_height) / 2));
  Material plaster = internal::Matte(b.Color(0.55f, 0.85f), 0.6f);
  plaster.texture = {Texture::Kind::kNoise, plaster.color * 0.9f, 0.05};
  b.Part(internal::PanelWithHoles({o.width, wall_height}, shifted), wall_frame, plaster, kWall,
         wall);
  AddRoof(b, o, eaves, slope);
  AddGutter(b, o, eaves);
  Material asphalt = internal::Matte({0.25f, 0.25f, 0.27f}, 0.15f);
  asphalt.texture = {Texture::Kind::kNoise, {0.3f, 0.3f, 0.3f}, 0.1};
  b.Part(MakePlane({o.width + 60, 60}), Pose({0, -25, 0}), asphalt, kGround);
  for (int t = 0; t < o.trees; ++t) {
    AddTree(b, {b.Uniform(-o.width / 2, o.width / 2),
                -b.Uniform(2.5, std::max(3.0, o.standoff - 3)), 0});
  }
  const Eigen::Vector3d eye(b.Uniform(-o.width / 8, o.width / 8), -o.standoff, 1.2);
  b.scene().laser_pose = internal::LaserFacing(eye, eye + Eigen::Vector3d::UnitY(), 15 * kPi / 180);
  b.scene().camera_pose = internal::LookAt(eye, {eye.x(), 0, eaves / 2});
  return b.Take();
}

}  // namespace percept::sim
