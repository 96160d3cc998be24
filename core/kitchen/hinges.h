// Door hinges (kitchen CRF paper, section V-B): a door opens about the edge
// of its face opposite the handle - the handle's nearest edge of the face
// rectangle decides - and drawers have none. The axis lies along that edge,
// `depth` metres behind the face (where the hinges sit on the door's back).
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
                                           int region_index, double depth = 0.02);

}  // namespace percept::kitchen
