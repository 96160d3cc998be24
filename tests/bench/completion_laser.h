// The laser of the amn paper's section-4 experiment, shared by the
// completion evaluation and benchmark: a tilting LMS200 at 0.25 degree
// steps, pitch -10..45 degrees, unorganized output.
#pragma once

#include <cstdint>

#include "core/sim/laser.h"

namespace percept::bench {

inline sim::LaserOptions FacadeExperimentLaser(uint64_t seed) {
  sim::LaserOptions o;
  o.angular_step_deg = 0.25;
  o.pitch_step_deg = 0.25;
  o.pitch_min_deg = -10;
  o.pitch_max_deg = 45;
  o.organized = false;
  o.seed = seed;
  return o;
}

}  // namespace percept::bench
