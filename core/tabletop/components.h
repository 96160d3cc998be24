// An object candidate's components from its amplitude regions (bln paper,
// section V and Fig. 5 left: "each connected group of points with the same
// label is considered a component", the groups being the regions grown in
// amplitude space), used by Segment(). Internal to core/tabletop.
//
// Splitting a candidate only by role and 3D connectivity leaves a mug's
// handle, a box's faces or a bottle's neck inside one `outside` component,
// so the component relations of VI-A (above / below, front / behind) can
// only restate the roles. Amplitude regions follow the parts: a box's faces
// meet the light at different angles and get distinct (range-compensated)
// amplitudes, a handle is a separate strip of the image.
#pragma once

#include <cstdint>
#include <vector>

#include "core/cloud/point_cloud.h"
#include "core/tabletop/segmentation.h"

namespace percept::tabletop {

struct RegionImage {
  uint32_t width = 0, height = 0;                 // The organized image.
  const cloud::Points* points = nullptr;          // One per pixel.
  const std::vector<PointRole>* roles = nullptr;  // One per pixel.
  const std::vector<int32_t>* region = nullptr;   // One per pixel: amplitude region, -1 none.
};

struct PartOptions {
  double gap = 0.02;      // Metres between 4-neighbours of one part.
  int min_points = 15;    // Smaller parts are not components.
  bool by_region = true;  // A part lies in one amplitude region.
  // > 0: a part is also smooth: neighbours' normals (PCA of the candidate's
  // points of the same role in a 5 x 5 window, within 2 gap) differ by less
  // than this (degrees), so a box's faces, a plate's rim and bottom, a
  // handle against its body are parts of their own.
  double smooth_deg = 0;
};

// The components of one candidate (cloud indices `candidate`): the
// candidate's points of one role (and one amplitude region, and smooth, as
// PartOptions say), connected in the image (4-neighbours no farther apart
// than `gap` metres), are a part; parts
// of at least min_points points are components; the points of smaller parts
// join the component they touch first (a breadth-first fill from all
// components at once, same role, same gap). Components are ordered by role
// (outside, near, shadow), then largest first. `rest` receives the points
// that reached no component (e.g. displaced low-confidence returns without
// a region), for the role-and-3D split.
std::vector<Component> RegionComponents(const RegionImage& image,
                                        const std::vector<uint32_t>& candidate,
                                        const PartOptions& options, std::vector<uint32_t>* rest);

}  // namespace percept::tabletop
