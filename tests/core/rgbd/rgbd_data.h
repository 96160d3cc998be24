// Where the tests and the evaluation of core/rgbd find labeled frames:
// simulated rooms by seed and the mOSD scenes in $PERCEPT_SHARED_DATA/mosd
// (core/rgbd/datasets.h gives the class grouping).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/rgbd/datasets.h"

namespace percept::rgbd::testing {

inline absl::StatusOr<LabeledFrame> SimRoom(uint64_t seed) { return SimRoomFrame(seed); }

inline std::string MosdDir() {
  const char* root = std::getenv("PERCEPT_SHARED_DATA");
  return root == nullptr ? std::string() : std::string(root) + "/mosd";
}
inline std::vector<int> MosdScenes() {
  return {0,  1,  2,  3,  4,  5,  6,  7,  8,  17, 18, 19, 20,
          25, 26, 27, 28, 33, 34, 35, 36, 37, 38, 39, 40};
}
inline std::string MosdPath(int n) { return MosdDir() + "/learn" + std::to_string(n) + ".pcd"; }
inline bool HaveMosd() { return !MosdDir().empty() && std::filesystem::exists(MosdPath(0)); }
inline absl::StatusOr<LabeledFrame> Mosd(int n) { return MosdFrame(MosdPath(n)); }

}  // namespace percept::rgbd::testing
