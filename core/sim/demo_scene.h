// A small labeled outdoor scene that percept generates itself: the quick
// start's fallback where the real Oakland scans (../shared/data/oakland) are
// absent. It is synthetic and named so everywhere it is used ("demo scene").
// Classes and raw label ids follow data/label_maps/oakland5.txt (wire 1100,
// pole 1103, facade 1400, ground 1200, vegetation 1300), so the same label
// map, training and evaluation commands apply to it. The full virtual
// sensors and scene library are core/sim's later work (virtual-sensor issue).
#pragma once

#include <cstdint>

#include "core/cloud/point_cloud.h"

namespace percept::sim {

struct DemoSceneOptions {
  uint64_t seed = 1;
  double length = 60.0;         // Street length along x, metres.
  double point_spacing = 0.15;  // Mean sample spacing on surfaces, metres.
  double noise = 0.01;          // Range noise sigma, metres.
};

// An unorganized cloud with fields x y z (float32), label (int32, raw ids as
// above) and confidence (float32, 2 = ground truth, as in Oakland files):
// a road with a building facade, poles carrying wires, and trees.
cloud::PointCloud MakeDemoStreet(const DemoSceneOptions& options);

}  // namespace percept::sim
