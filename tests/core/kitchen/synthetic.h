// Synthetic clouds for the kitchen tests: sampled boxes and planes with
// Gaussian noise.
#pragma once

#include <random>

#include <Eigen/Core>

#include "core/cloud/point_cloud.h"

namespace percept::kitchen::testing {

// Points on the rectangle origin + s * a + t * b (s, t in [0, 1]) every
// `step` metres, with N(0, noise) along the normal.
inline void AddRectangle(const Eigen::Vector3f& origin, const Eigen::Vector3f& a,
                         const Eigen::Vector3f& b, float step, float noise, std::mt19937& rng,
                         cloud::Points* out) {
  std::normal_distribution<float> n(0, noise);
  const Eigen::Vector3f normal = a.cross(b).normalized();
  const int na = static_cast<int>(a.norm() / step), nb = static_cast<int>(b.norm() / step);
  for (int i = 0; i <= na; ++i) {
    for (int j = 0; j <= nb; ++j) {
      out->push_back(origin + a * (static_cast<float>(i) / na) + b * (static_cast<float>(j) / nb) +
                     normal * n(rng));
    }
  }
}

// The six inner faces of an axis-aligned box room [0, size].
inline cloud::Points BoxRoom(const Eigen::Vector3f& size, float step, float noise, uint32_t seed,
                             bool floor = true, bool ceiling = true) {
  std::mt19937 rng(seed);
  cloud::Points p;
  const Eigen::Vector3f x(size.x(), 0, 0), y(0, size.y(), 0), z(0, 0, size.z());
  if (floor) AddRectangle({0, 0, 0}, x, y, step, noise, rng, &p);
  if (ceiling) AddRectangle(z, x, y, step, noise, rng, &p);
  AddRectangle({0, 0, 0}, x, z, step, noise, rng, &p);
  AddRectangle(y, x, z, step, noise, rng, &p);
  AddRectangle({0, 0, 0}, y, z, step, noise, rng, &p);
  AddRectangle(x, y, z, step, noise, rng, &p);
  return p;
}

}  // namespace percept::kitchen::testing
