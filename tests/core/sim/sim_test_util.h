// Small scenes and statistics shared by the core/sim tests.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/cloud/point_cloud.h"
#include "core/sim/ray_caster.h"
#include "core/sim/scene.h"

namespace percept::sim::testing {

// A matte material of the given near-IR reflectance.
Material Matte(float reflectance);
// A wall: the plane x = distance facing the origin, 40 x 40 m.
void AddWall(Scene* scene, double distance, const Material& material, int32_t label = 1);
// A box of `size` centred at `centre`.
void AddBox(Scene* scene, const Eigen::Vector3d& centre, const Eigen::Vector3d& size,
            const Material& material, int32_t label, int32_t instance = 0);
std::unique_ptr<RayCaster> Caster(const Scene& scene);

// Field values of a cloud (element 0, as double / int).
std::vector<double> Floats(const cloud::PointCloud& cloud, const char* field);
std::vector<int32_t> Ints(const cloud::PointCloud& cloud, const char* field);
cloud::Points Xyz(const cloud::PointCloud& cloud);

double Mean(const std::vector<double>& v);
double StdDev(const std::vector<double>& v);

}  // namespace percept::sim::testing
