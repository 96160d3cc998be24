// One call from a scene family, a sensor and a seed to a capture with its
// ground truth, and its on-disk form - what `percept sim SCENE --sensor
// SENSOR --seed N --out DIR [--param KEY=VALUE]...` runs. A capture folder
// holds:
//   cloud.pcd           the sensor's cloud (sensor.h: x y z, the sensor's
//                       channels, label, instance, artifact), world frame,
//                       VIEWPOINT = sensor pose
//   <image>.png         depth (16-bit, mm), amplitude and confidence
//                       (16-bit), thermal (16-bit, centi-kelvin), rgb (8-bit)
//   ground_truth.json   family, seed, sensor, classes, objects (instance,
//                       label, class, kind, parent, pose, box in the world,
//                       contents temperature), fixtures, hinges, sensor pose,
//                       calibration (intrinsics and extrinsics of every
//                       image), the files and the rays cast
// Poses in JSON: {"translation": [x, y, z], "quaternion": [w, x, y, z]}
// (world <- frame).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/sim/scene.h"
#include "core/sim/sensor.h"

namespace percept::sim {

struct SimRequest {
  std::string family;  // scenes.h: facade, tabletop, room, kitchen, localization.
  std::string sensor;  // laser, tof, kinect; empty: the family's default.
  uint64_t seed = 1;   // Scene and noise.
  // KEY=VALUE overrides of the sensor's options (laser.h, tof.h, kinect.h)
  // and then of the family's options (scenes.h), in order.
  std::vector<std::pair<std::string, std::string>> params;
};

struct Simulation {
  Scene scene;
  SensorOutput output;
};

// INVALID_ARGUMENT for a bad option or param (naming it and listing the
// valid keys), NOT_FOUND for an unknown family or sensor.
absl::StatusOr<Simulation> Simulate(const SimRequest& request);

nlohmann::json GroundTruthJson(const Scene& scene, const SensorOutput& output, uint64_t seed);

// Writes the capture folder (created if missing).
absl::Status WriteCapture(const Simulation& simulation, uint64_t seed, const std::string& dir);

}  // namespace percept::sim
