// Amplitude-space region growing over an organized TOF image (bln paper,
// section V), used by Segment(). Internal to core/tabletop.
#pragma once

#include <cstdint>
#include <vector>

#include "core/cloud/point_cloud.h"
#include "core/tabletop/segmentation.h"

namespace percept::tabletop {

struct AmplitudeInput {
  uint32_t width = 0, height = 0;                 // The organized image.
  const std::vector<float>* amplitude = nullptr;  // One per pixel.
  const cloud::Points* points = nullptr;          // One per pixel (NaN: invalid).
  Segmentation* seg = nullptr;  // Plane and geometric roles in; roles refined out.
  // Out when not null: per pixel the id of its amplitude region, -1 none.
  std::vector<int32_t>* region = nullptr;
};

// Estimates mu, sigma over T and mu-bar (equation 1) over T's 4-neighbour
// pairs, grows regions with |a_i - a_j| <= mu-bar / 2 between neighbours
// and |a - a_seed| <= 2 sigma, then relabels: a region mostly in T whose
// mean amplitude is within 2 sigma of mu (and whose normal agrees with the
// table's) is table; a small distinctive region near the plane is shadow;
// table points of other regions are near (e.g. silverware, flat plates).
AmplitudeStats GrowAmplitudeRegions(const AmplitudeInput& in, const SegmentationOptions& options);

}  // namespace percept::tabletop
