// The scene library of core/sim: randomized scenes with ground truth for
// the methods of the papers, each built in a few lines over the scene API
// (scene.h). The same family and seed always give the same scene; training
// and test sets use disjoint seeds. Label ids per family: labels.h (and
// data/label_maps/sim_<family>.txt). World frame: metres, z up.
//
//   facade        a building front: walls with rows of windows of two or
//                 three kinds and sizes, roof windows, gutters and down
//                 pipes, trees occluding parts of it (AMN paper, section 3).
//                 Sensor: laser.
//   tabletop      a table with boxes, plates, glasses, mugs, bottles and
//                 silverware, sometimes touching; hot, cold or room-
//                 temperature contents (BLN paper). Sensors: tof, kinect.
//   room          an indoor room: walls, a textured floor (carpet, tiles or
//                 grid), furniture, objects on the floor and on furniture,
//                 stacked (rgbd-mrf paper). Sensor: kinect.
//   kitchen       floor, ceiling, walls, a row of cupboards, drawers, oven,
//                 dishwasher and fridge with handles and knobs under a
//                 counter, wall cupboards, a table and shelves; fixtures and
//                 hinges in the ground truth (kitchen CRF paper). Sensors:
//                 laser, kinect.
//   localization  a room with chairs, Kurt3D-like six-wheeled robots,
//                 Volksbot-like frame robots and people at random poses
//                 (cascade paper). Sensor: laser.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/sim/params.h"
#include "core/sim/scene.h"

namespace percept::sim {

struct FacadeOptions {
  double width = 24;     // Wall length, metres, [6, 100].
  int floors = 3;        // [1, 8]; 3.2 m each.
  int window_kinds = 3;  // Distinct window kinds, [1, 3] (single, double, tall).
  int trees = 2;         // Trees in front, [0, 20].
  bool roof_windows = true;
  double standoff = 12;  // Laser distance from the wall, metres, > 2.
};

struct TabletopOptions {
  int objects = 8;                    // [1, 30].
  double hot_probability = 0.3;       // Share of vessels with hot contents.
  double cold_probability = 0.3;      // With cold contents; the rest room temperature.
  double touching_probability = 0.2;  // Objects placed against a previous one.
  double view_distance = 1.1;         // Camera to table centre, metres.
};

struct RoomOptions {
  int objects = 8;  // On the floor and on furniture, [0, 40].
  double stacked_probability = 0.3;
  int ground = -1;  // Floor texture: 0 carpet, 1 tiles, 2 grid; -1: random.
};

struct KitchenOptions {
  int units = 6;  // Floor units along the back wall, [2, 10].
  bool wall_cupboards = true;
  bool table = true;
};

struct LocalizationOptions {
  int chairs = 3;  // Each [0, 10].
  int kurts = 1;
  int volksbots = 1;
  int people = 2;
  // true: every chair is one design (seat 45 x 45 cm at 45 cm, back 42.5 cm:
  // the middle of the random ranges) and every parametric person 1.75 m
  // tall, as a model database of known objects (the cascade paper matches
  // one stored model per object) needs for centimetre poses; false: each
  // chair's width, seat and back height and each person's height are drawn
  // per instance. The random draws are made either way, so a seed gives
  // the same layout, headings and other objects in both modes.
  bool fixed_sizes = false;
  // A point model (PCD/PLY, metres, z up or Kinect camera axes) for people;
  // empty: the parametric body. Kinect-view models (y down) are turned upright.
  std::string person_model;
};

struct SceneOptions {
  uint64_t seed = 1;
  FacadeOptions facade;
  TabletopOptions tabletop;
  RoomOptions room;
  KitchenOptions kitchen;
  LocalizationOptions localization;
};

// "facade", "tabletop", "room", "kitchen", "localization".
const std::vector<std::string>& SceneFamilies();
// The sensors a family is meant for, the default first.
std::vector<std::string> FamilySensors(std::string_view family);
// The `--param` fields of a family's options; NOT_FOUND for an unknown family.
absl::StatusOr<ParamList> FamilyParams(std::string_view family, SceneOptions* options);
// Builds the scene; INVALID_ARGUMENT naming the field for bad options,
// NOT_FOUND for an unknown family.
absl::StatusOr<Scene> MakeScene(std::string_view family, const SceneOptions& options);

absl::StatusOr<Scene> MakeFacade(const FacadeOptions& options, uint64_t seed);
absl::StatusOr<Scene> MakeTabletop(const TabletopOptions& options, uint64_t seed);
absl::StatusOr<Scene> MakeRoom(const RoomOptions& options, uint64_t seed);
absl::StatusOr<Scene> MakeKitchen(const KitchenOptions& options, uint64_t seed);
absl::StatusOr<Scene> MakeLocalization(const LocalizationOptions& options, uint64_t seed);

}  // namespace percept::sim
