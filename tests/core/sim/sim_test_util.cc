#include "tests/core/sim/sim_test_util.h"

#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

namespace percept::sim::testing {

Material Matte(float reflectance) {
  Material m;
  m.reflectance = reflectance;
  return m;
}

void AddWall(Scene* scene, double distance, const Material& material, int32_t label) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(distance, 0, 0);
  pose.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  scene->AddMesh(MakePlane({40, 40}), pose, Surface{material, label, 0});
}

void AddBox(Scene* scene, const Eigen::Vector3d& centre, const Eigen::Vector3d& size,
            const Material& material, int32_t label, int32_t instance) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = centre;
  scene->AddMesh(MakeBox(size), pose, Surface{material, label, instance});
}

std::unique_ptr<RayCaster> Caster(const Scene& scene) {
  auto caster = RayCaster::Create(scene);
  EXPECT_TRUE(caster.ok()) << caster.status();
  return std::move(*caster);
}

std::vector<double> Floats(const cloud::PointCloud& cloud, const char* field) {
  auto v = cloud::ReadFloatField(cloud, field);
  EXPECT_TRUE(v.ok()) << v.status();
  return std::vector<double>(v->begin(), v->end());
}

std::vector<int32_t> Ints(const cloud::PointCloud& cloud, const char* field) {
  auto v = cloud::ReadIntField(cloud, field);
  EXPECT_TRUE(v.ok()) << v.status();
  return *v;
}

cloud::Points Xyz(const cloud::PointCloud& cloud) {
  auto p = cloud::ReadPoints(cloud);
  EXPECT_TRUE(p.ok()) << p.status();
  return *p;
}

double Mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double StdDev(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace percept::sim::testing
