// Labeled RGB-D frames for evaluation and tests, in the classes of frame.h:
//   simulated rooms: core/sim `room` seen by the Kinect model; wall -> wall,
//     ground -> ground, objects and furniture -> object (the grouping of
//     data/label_maps/sim_room.txt, following the paper's database where
//     desks, shelves and suitcases that carry objects are objects);
//   mOSD tabletop clouds (learnN.pcd): raw 1-9 (table) -> ground, >= 20
//     (objects) -> object (data/label_maps/mosd_rgbd.txt), 0 ignored.
// Pixels without depth get truth -1.
#pragma once

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "core/rgbd/frame.h"

namespace percept::rgbd {

absl::StatusOr<LabeledFrame> SimRoomFrame(uint64_t seed);
absl::StatusOr<LabeledFrame> MosdFrame(const std::string& path);

}  // namespace percept::rgbd
