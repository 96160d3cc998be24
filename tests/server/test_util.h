// Shared fixtures of the server tests: scratch directories, small synthetic
// labeled clouds and hand-made models, so every test runs in seconds.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/cloud/point_cloud.h"
#include "percept/v1/cloud.pb.h"
#include "percept/v1/model.pb.h"

namespace percept::server::testing {

// A fresh directory under the system temp dir, removed with its content.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Two labeled planes, 2 m x 2 m each, sampled on a jittered grid of
// `spacing` metres: a horizontal floor at z = 0 (raw label `floor_label`)
// and a vertical wall x = 1.5 (raw label `wall_label`). Fields x y z
// (float32) and label (int32).
cloud::PointCloud TwoPlanes(uint64_t seed = 1, double spacing = 0.1, int32_t floor_label = 1,
                            int32_t wall_label = 2);

// The wire form of `cloud` (cloud::ToProto).
v1::PointCloud Message(const cloud::PointCloud& cloud);

// Sets x, y and z of every point to NaN.
void MakeAllNaN(cloud::PointCloud& cloud);

// A loadable POINTWISE model with zero weights (every point gets class 0)
// over the default features, with `classes` classes named "c0", "c1", ...
v1::Model TinyPointwiseModel(int classes = 2);

// A Prometheus text exposition as "name{labels}" -> value, one entry per
// sample line (what /metrics serves).
std::map<std::string, double> ParseMetrics(const std::string& text);

// Writes `bytes` to `path`, creating parent directories.
void WriteFile(const std::filesystem::path& path, const std::string& bytes);

}  // namespace percept::server::testing
