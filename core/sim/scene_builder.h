// Internal to the scene library: a seeded random source and shorthands for
// placing parts and objects, so that each scene reads as a short recipe.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/sim/scene.h"

namespace percept::sim::internal {

// A pose from a translation and a yaw about z (radians).
Eigen::Isometry3d Pose(const Eigen::Vector3d& t, double yaw = 0);
// A pose from a translation and roll, pitch, yaw (radians, applied z y x).
Eigen::Isometry3d Pose(const Eigen::Vector3d& t, double roll, double pitch, double yaw);
// A camera optical frame at `eye` looking at `target` (image x right, y down).
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);
// A laser frame (x forward, z up) at `eye` facing `target` in yaw, tilted
// up by `pitch` radians.
Eigen::Isometry3d LaserFacing(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                              double pitch = 0);

Material Matte(const Eigen::Vector3f& color, float reflectance);
Material Glass();
Material Metal();

// A rectangle of `size` (x, y) in the plane z = 0 of its frame, centred,
// with rectangular holes (min/max corners in that frame). Cells of the
// grid the hole edges span, minus the holes.
Mesh PanelWithHoles(const Eigen::Vector2d& size, const std::vector<Eigen::AlignedBox2d>& holes);

class Builder {
 public:
  Builder(std::string family, uint64_t seed);

  double Uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng_); }
  int Int(int lo, int hi) { return std::uniform_int_distribution<>(lo, hi)(rng_); }
  bool Chance(double p) { return Uniform(0, 1) < p; }
  std::mt19937_64& rng() { return rng_; }
  Eigen::Vector3f Color(float lo = 0.1f, float hi = 0.9f);

  // Adds a mesh part with ground truth.
  void Part(const Mesh& mesh, const Eigen::Isometry3d& pose, const Material& material,
            int32_t label, int32_t instance = 0);
  // Registers an object (class name from the family's classes) and returns its instance.
  int32_t Object(int32_t label, const Eigen::Isometry3d& pose, const Eigen::Vector3d& box_center,
                 const Eigen::Vector3d& box_size, std::string kind = "", int32_t parent = 0);
  Scene& scene() { return scene_; }
  Scene Take() { return std::move(scene_); }

 private:
  Scene scene_;
  std::mt19937_64 rng_;
};

}  // namespace percept::sim::internal
