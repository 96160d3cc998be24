// Class label ids of the scene library (scenes.h), one id space per scene
// family; 0 always means "no label". Every point a sensor returns carries
// one of these in `label` (and the object's instance id in `instance`).
// data/label_maps/sim_<family>.txt groups them into the classes the
// methods of later issues learn (same format as oakland5.txt).
#pragma once

#include <cstdint>

namespace percept::sim::labels {

// Building facades (AMN paper, section 3: window / wall / gutter; trees occlude).
namespace facade {
constexpr int32_t kWall = 1;
constexpr int32_t kWindow = 2;  // Frame, glass, reveal and what is seen through it.
constexpr int32_t kGutter = 3;  // Eaves gutter and down pipes.
constexpr int32_t kTree = 4;
constexpr int32_t kGround = 5;
constexpr int32_t kRoof = 6;
}  // namespace facade

// Table settings (BLN paper: categories of objects on a table).
namespace tabletop {
constexpr int32_t kTable = 1;
constexpr int32_t kFloor = 2;
constexpr int32_t kWall = 3;
constexpr int32_t kBox = 10;
constexpr int32_t kPlate = 11;
constexpr int32_t kGlass = 12;
constexpr int32_t kMug = 13;
constexpr int32_t kBottle = 14;
constexpr int32_t kSilverware = 15;
}  // namespace tabletop

// Indoor rooms seen by RGB-D (rgbd-mrf paper: wall / ground / object).
namespace room {
constexpr int32_t kWall = 1;
constexpr int32_t kGround = 2;
constexpr int32_t kObject = 3;
constexpr int32_t kFurniture = 4;  // Tables and shelves objects stand on (an "object" too).
}  // namespace room

// Kitchens (kitchen CRF paper: horizontal planes floor / table / ceiling,
// vertical walls and furniture, furniture types, fixtures).
namespace kitchen {
constexpr int32_t kFloor = 1;
constexpr int32_t kCeiling = 2;
constexpr int32_t kWall = 3;
constexpr int32_t kTable = 4;
constexpr int32_t kCounter = 5;  // Counter tops (horizontal, "table" in the paper).
constexpr int32_t kShelf = 6;
constexpr int32_t kCupboard = 10;  // Door fronts.
constexpr int32_t kDrawer = 11;
constexpr int32_t kOven = 12;
constexpr int32_t kDishwasher = 13;
constexpr int32_t kFridge = 14;
constexpr int32_t kSide = 15;  // Carcass sides and plinths (vertical side faces).
constexpr int32_t kHandle = 20;
constexpr int32_t kKnob = 21;
}  // namespace kitchen

// Rooms for object localization (cascade paper: chair, Kurt robot,
// Volksbot robot, human).
namespace localization {
constexpr int32_t kFloor = 1;
constexpr int32_t kWall = 2;
constexpr int32_t kCeiling = 3;
constexpr int32_t kClutter = 4;  // Tables, cabinets, boxes.
constexpr int32_t kChair = 10;
constexpr int32_t kKurt = 11;
constexpr int32_t kVolksbot = 12;
constexpr int32_t kPerson = 13;
}  // namespace localization

}  // namespace percept::sim::labels
