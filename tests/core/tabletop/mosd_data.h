// The mOSD tabletop clouds in $PERCEPT_SHARED_DATA/mosd (learnN.pcd; raw
// labels: 0 invalid, 1-9 table, 20-29 first object's parts, 30-39 the
// second's, ...): paths and the per-point instance ids. MosdObjects: one id
// per object (label / 10, its parts merged, as the dataset's README does
// for object-level scoring); MosdParts: each labeled part its own id (the
// modified OSD's separate disjoint parts). Table and invalid: -1.
#pragma once

#include <cstdlib>
#include <string>
#include <vector>

#include "core/cloud/io.h"

namespace percept::tabletop::testing {

inline std::string MosdDir() {
  const char* root = std::getenv("PERCEPT_SHARED_DATA");
  return root == nullptr ? std::string() : std::string(root) + "/mosd";
}

inline std::vector<int> MosdBoxes() { return {0, 1, 2, 3, 4, 5, 6, 7, 8}; }
inline std::vector<int> MosdCylinders() { return {33, 34, 35, 36, 37, 38, 39, 40}; }
inline std::vector<int> MosdAll() {
  return {0,  1,  2,  3,  4,  5,  6,  7,  8,  17, 18, 19, 20,
          25, 26, 27, 28, 33, 34, 35, 36, 37, 38, 39, 40};
}
inline std::string MosdPath(int n) { return MosdDir() + "/learn" + std::to_string(n) + ".pcd"; }

inline std::vector<int32_t> MosdIds(const cloud::PointCloud& cloud, int divisor) {
  std::vector<int32_t> instance;
  auto raw = cloud::ReadIntField(cloud, "label");
  if (!raw.ok()) return instance;
  for (int32_t l : *raw) instance.push_back(l >= 20 ? l / divisor : -1);
  return instance;
}
inline std::vector<int32_t> MosdObjects(const cloud::PointCloud& cloud) {
  return MosdIds(cloud, 10);
}
inline std::vector<int32_t> MosdParts(const cloud::PointCloud& cloud) { return MosdIds(cloud, 1); }

}  // namespace percept::tabletop::testing
