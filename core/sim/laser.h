// A tilting 2D laser scanner (SICK LMS200 class on a pitching mount, as on
// Kurt3D and the facade robot of the AMN paper): a 180 degree fan of beams
// in the scanner's x-y plane, swept in pitch about its y axis. Sensor frame:
// x forward, y left, z up; the beam of yaw phi and pitch theta points along
// (cos phi cos theta, sin phi, cos phi sin theta).
//
// Per return: range noise N(0, range_sigma); `reflectance` = surface
// near-IR reflectance x |cos incidence| with multiplicative noise; no return
// beyond the reflectance-dependent range; mixed pixels at depth edges
// (ranges blended between the two surfaces a beam straddles); panes of glass
// return with glass_return_probability, otherwise the beam passes through;
// specular metal drops out with specular_dropout_probability. Organized
// output: height = pitch lines (bottom to top), width = beams (right to
// left).
#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/sim/params.h"
#include "core/sim/ray_caster.h"
#include "core/sim/sensor.h"

namespace percept::sim {

struct LaserOptions {
  double fov_deg = 180;           // Fan width, (0, 360]. LMS200: 180 (or 100).
  double angular_step_deg = 0.5;  // Beam spacing in the fan. LMS200: 0.25, 0.5 or 1.
  double pitch_min_deg = -30;     // Tilt sweep, degrees, [-90, 90], min < max.
  double pitch_max_deg = 30;
  double pitch_step_deg = 0.5;  // Between scan lines, > 0.
  double range_sigma = 0.01;    // Range noise sigma, metres (LMS200: about 1 cm).
  double max_range = 80;        // Absolute limit, metres (LMS200: 80).
  // Range reached on a 10 % reflectance target; brighter surfaces reach
  // range_at_10_percent * sqrt(reflectance / 0.1), up to max_range.
  double range_at_10_percent = 30;
  double min_range = 0.1;                     // Metres.
  double reflectance_noise = 0.02;            // Relative sigma of the reflectance value.
  double mixed_pixel_probability = 0.5;       // Share of edge beams that blend ranges, [0, 1].
  double mixed_pixel_min_gap = 0.1;           // Depth step that makes an edge, metres.
  double glass_return_probability = 0.3;      // [0, 1].
  double specular_dropout_probability = 0.5;  // [0, 1].
  bool organized = true;  // Keep every beam (NaN where none) as scan lines x beams.
  uint64_t seed = 1;      // Noise seed.
  int threads = 0;        // 0: one per core.

  absl::Status Validate() const;  // Names the first bad field.
  ParamList Params();
};

// Scans `caster`'s scene from `pose` (world <- sensor).
absl::StatusOr<SensorOutput> ScanLaser(const RayCaster& caster, const Eigen::Isometry3d& pose,
                                       const LaserOptions& options);

}  // namespace percept::sim
