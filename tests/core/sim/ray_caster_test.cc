#include "core/sim/ray_caster.h"

#include <gtest/gtest.h>

#include "tests/core/sim/sim_test_util.h"

namespace percept::sim {
namespace {

using testing::AddBox;
using testing::Caster;
using testing::Matte;

TEST(RayCasterTest, HitsTheNearestSurfaceWithItsGeometryAndNormal) {
  Scene scene;
  AddBox(&scene, {5, 0, 0}, {1, 1, 1}, Matte(0.5f), 7, 3);
  AddBox(&scene, {10, 0, 0}, {1, 1, 1}, Matte(0.5f), 8, 4);
  auto caster = Caster(scene);
  Ray ray;
  const Hit hit = caster->Cast(ray);
  ASSERT_TRUE(hit.hit());
  EXPECT_NEAR(hit.t, 4.5f, 1e-5);
  EXPECT_EQ(scene.surface(hit.geometry).label, 7);
  EXPECT_EQ(scene.surface(hit.geometry).instance, 3);
  EXPECT_NEAR(hit.normal.x(), -1.0f, 1e-5);
  ray.tnear = 6;
  EXPECT_EQ(scene.surface(caster->Cast(ray).geometry).label, 8);
  ray.direction = Eigen::Vector3f::UnitZ();
  EXPECT_FALSE(caster->Cast(ray).hit());
}

TEST(RayCasterTest, CastAllMatchesSingleRaysOnEveryThreadCount) {
  Scene scene;
  AddBox(&scene, {3, 0, 0}, {1, 4, 4}, Matte(0.5f), 1);
  scene.AddPoints({{2, 0.5f, 0.5f}}, 0.1f, Eigen::Isometry3d::Identity(),
                  Surface{Matte(0.5f), 2, 0});
  auto caster = Caster(scene);
  std::vector<Ray> rays(5000);
  for (size_t i = 0; i < rays.size(); ++i) {
    rays[i].direction = Eigen::Vector3f(1, -1 + 2.0f * i / rays.size(), 0.25f).normalized();
  }
  rays[0].direction = Eigen::Vector3f(2, 0.5f, 0.5f).normalized();
  for (int threads : {1, 2, 3}) {
    std::vector<Hit> hits;
    caster->CastAll(rays, &hits, threads);
    ASSERT_EQ(hits.size(), rays.size());
    for (size_t i = 0; i < rays.size(); i += 97) {
      const Hit single = caster->Cast(rays[i]);
      EXPECT_EQ(hits[i].geometry, single.geometry);
      EXPECT_FLOAT_EQ(hits[i].t, single.t);
    }
    EXPECT_EQ(scene.surface(hits[0].geometry).label, 2);  // The sphere point.
  }
}

TEST(RayCasterTest, ParallelForCoversEveryIndexOnce) {
  std::vector<int> seen(100000, 0);
  ParallelFor(seen.size(), 2, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) ++seen[i];
  });
  for (int s : seen) ASSERT_EQ(s, 1);
}

}  // namespace
}  // namespace percept::sim
