// Small synthetic tabletop clouds for unit tests: a horizontal table at
// z = 0 sampled on a grid, boxes standing on it (their visible faces
// sampled), instance ids per point, the sensor above and in front.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "core/cloud/point_cloud.h"

namespace percept::tabletop::testing {

struct SyntheticBox {
  Eigen::Vector3f center;  // Of the base, on the table.
  Eigen::Vector3f size;    // x, y, z extents, metres.
};

struct SyntheticScene {
  cloud::PointCloud cloud;
  std::vector<int32_t> instance;  // -1 table, k for box k.
};

inline void AddFace(const Eigen::Vector3f& origin, const Eigen::Vector3f& u,
                    const Eigen::Vector3f& v, float step, int32_t id, std::mt19937& rng,
                    cloud::Points* points, std::vector<int32_t>* ids) {
  std::normal_distribution<float> noise(0, 0.001f);
  const int nu = static_cast<int>(u.norm() / step), nv = static_cast<int>(v.norm() / step);
  for (int i = 0; i <= nu; ++i) {
    for (int j = 0; j <= nv; ++j) {
      Eigen::Vector3f p =
          origin + u * (static_cast<float>(i) / nu) + v * (static_cast<float>(j) / nv);
      p.z() += noise(rng);
      points->push_back(p);
      ids->push_back(id);
    }
  }
}

// table_size 0: no table.
inline SyntheticScene MakeScene(float table_size, const std::vector<SyntheticBox>& boxes,
                                uint32_t seed = 1) {
  std::mt19937 rng(seed);
  cloud::Points points;
  std::vector<int32_t> ids;
  const float step = 0.005f;
  if (table_size > 0) {
    const float h = table_size / 2;
    AddFace({-h, -h, 0}, {table_size, 0, 0}, {0, table_size, 0}, step, -1, rng, &points, &ids);
  }
  for (size_t k = 0; k < boxes.size(); ++k) {
    const auto& b = boxes[k];
    const Eigen::Vector3f lo = b.center - Eigen::Vector3f(b.size.x() / 2, b.size.y() / 2, 0);
    const int32_t id = static_cast<int32_t>(k);
    // Top, front (towards -y, the sensor side) and left faces.
    AddFace(lo + Eigen::Vector3f(0, 0, b.size.z()), {b.size.x(), 0, 0}, {0, b.size.y(), 0}, step,
            id, rng, &points, &ids);
    AddFace(lo + Eigen::Vector3f(0, 0, 0.003f), {b.size.x(), 0, 0}, {0, 0, b.size.z() - 0.003f},
            step, id, rng, &points, &ids);
    AddFace(lo + Eigen::Vector3f(0, 0, 0.003f), {0, b.size.y(), 0}, {0, 0, b.size.z() - 0.003f},
            step, id, rng, &points, &ids);
  }
  SyntheticScene scene;
  scene.cloud = cloud::FromPoints(points);
  scene.cloud.sensor_origin.translation() = Eigen::Vector3d(0, -0.8, 0.9);
  scene.instance = ids;
  return scene;
}

}  // namespace percept::tabletop::testing
