// Door hinges (kitchen CRF paper, section V-B): a door opens about the edge
// of its face opposite the handle - the handle's nearest edge of the face
// rectangle decides - and drawers have none. The axis lies along that edge,
// `depth` metres behind the face (where the hinges sit on the door's back).
//
// Addition to the paper (`along_handle`, default on): only the two edges
// parallel to the handle's bar are candidates - a vertical bar sits by the
// opening edge of a side-hinged door, a horizontal one by the top of a
// bottom-hinged flap. Without it, a wall cupboard's vertical bar mounted low
// (its centre 5-6 cm above the bottom edge, and 2 cm from the side edge
// only when the face rectangle is right) made the bottom edge the nearest
// one whenever the rectangle's side edge was a few centimetres off or
// another front's piece widened the region: a "top" hinge.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/kitchen/features.h"
#include "core/kitchen/fixtures.h"

namespace percept::kitchen {

struct DetectedHinge {
  int region = -1;
  std::string side;  // "left", "right" (the viewer's, facing the door), "bottom", "top".
  Eigen::Vector3f point = Eigen::Vector3f::Zero();  // On the axis, at the face's middle.
  Eigen::Vector3f axis = Eigen::Vector3f::UnitZ();  // Unit.
};

// The hinge of a door face with `fixtures` on it (its handles; knobs are not
// used); nullopt without a handle.
std::optional<DetectedHinge> EstimateHinge(const RegionGeometry& face,
                                           const Eigen::Vector3f& normal,
                                           const std::vector<const DetectedFixture*>& fixtures,
                                           int region_index, double depth = 0.02,
                                           bool along_handle = true);

}  // namespace percept::kitchen
