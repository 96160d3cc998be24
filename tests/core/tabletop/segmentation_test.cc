// Segmentation on synthetic scenes: the table, the objects on it, and the
// edge cases (no table, a table without objects, bad options).
#include "core/tabletop/segmentation.h"

#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <random>

#include "core/cloud/point_cloud.h"
#include "core/tabletop/features.h"
#include "core/tabletop/scoring.h"
#include "tests/core/tabletop/synthetic_scene.h"

namespace percept::tabletop {
namespace {

using testing::MakeScene;

TEST(Segmentation, FindsTheTableAndEachBoxOnIt) {
  const auto scene = MakeScene(
      1.0f, {{{-0.2f, 0.1f, 0}, {0.1f, 0.08f, 0.15f}}, {{0.2f, 0.0f, 0}, {0.06f, 0.06f, 0.1f}}});
  auto seg = Segment(scene.cloud, {});
  ASSERT_TRUE(seg.ok()) << seg.status();
  ASSERT_TRUE(seg->table_found);
  EXPECT_GT(seg->normal.z(), 0.99f);  // Towards the sensor, which is above.
  EXPECT_NEAR(seg->d, 0, 0.003);
  EXPECT_GE(seg->hull.size(), 4u);
  ASSERT_EQ(seg->objects.size(), 2u);
  const auto score = ScoreSegmentation(seg->objects, scene.instance);
  EXPECT_EQ(score.matched, 2);
  for (const auto& o : seg->objects) {
    ASSERT_FALSE(o.components.empty());
    EXPECT_EQ(o.components.front().role, PointRole::kOutside);
    EXPECT_FALSE(o.low_confidence_region);  // No confidence field: surfaces.
  }
  auto features = ComputeFeatures(scene.cloud, *seg, {}, {});
  ASSERT_TRUE(features.ok()) << features.status();
  for (const auto& f : *features) EXPECT_EQ(f.labels.at("appearance"), "opaque");
  EXPECT_EQ(seg->amplitude.used, false);  // No amplitude field: geometry only.
}

TEST(Segmentation, ACloudWithoutAPlaneHasNoTableAndNoObjects) {
  cloud::Points points;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int i = 0; i < 20000; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  auto seg = Segment(cloud::FromPoints(points), {});
  ASSERT_TRUE(seg.ok()) << seg.status();
  EXPECT_FALSE(seg->table_found);
  EXPECT_TRUE(seg->objects.empty());
  EXPECT_TRUE(seg->table_indices.empty());
}

TEST(Segmentation, ATableWithoutObjectsHasNoCandidates) {
  const auto scene = MakeScene(0.8f, {});
  auto seg = Segment(scene.cloud, {});
  ASSERT_TRUE(seg.ok()) << seg.status();
  EXPECT_TRUE(seg->table_found);
  EXPECT_TRUE(seg->objects.empty());
  EXPECT_GT(seg->table_indices.size(), 0.95 * scene.cloud.size());
}

TEST(Segmentation, AnUpConstraintRejectsAVerticalPlane) {
  // The same table turned on its side: a wall.
  auto scene = MakeScene(0.8f, {});
  auto points = cloud::ReadPoints(scene.cloud);
  ASSERT_TRUE(points.ok());
  for (auto& p : *points) p = Eigen::Vector3f(p.x(), p.z(), p.y());
  SegmentationOptions o;
  o.up = Eigen::Vector3f::UnitZ();
  auto seg = Segment(cloud::FromPoints(*points), o);
  ASSERT_TRUE(seg.ok()) << seg.status();
  EXPECT_FALSE(seg->table_found);
}

TEST(Segmentation, RejectsBadOptionsNamingTheField) {
  SegmentationOptions o;
  o.plane_distance = 0;
  auto seg = Segment(MakeScene(0.5f, {}).cloud, o);
  ASSERT_FALSE(seg.ok());
  EXPECT_NE(seg.status().message().find("plane_distance"), std::string::npos);
}

}  // namespace
}  // namespace percept::tabletop

namespace percept::tabletop {
namespace {

// An organized 121 x 81 view of a 1.2 x 0.8 m table (1 cm grid) seen
// obliquely from (0, -1.2, 0.8), amplitude = reflectance / r^2 with 3 %
// noise: table 0.5, a flat 3 x 8 cm metal strip (a knife) 0.3 in its plane.
cloud::PointCloud StripOnTable(std::vector<char>* strip) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 1);
  const Eigen::Vector3f sensor(0, -1.2f, 0.8f);
  const uint32_t w = 121, h = 81;
  cloud::Points points;
  std::vector<double> amplitude;
  strip->clear();
  for (uint32_t v = 0; v < h; ++v) {
    for (uint32_t u = 0; u < w; ++u) {
      const Eigen::Vector3f p(0.01f * u - 0.6f, 0.01f * v - 0.4f,
                              0.001f * static_cast<float>(noise(rng)));
      const bool metal = u >= 60 && u < 63 && v >= 40 && v < 48;
      points.push_back(p);
      strip->push_back(metal);
      amplitude.push_back((metal ? 0.3 : 0.5) / (p - sensor).squaredNorm() *
                          (1 + 0.03 * noise(rng)));
    }
  }
  cloud::PointCloud c = cloud::FromPoints(points);
  c.width = w;
  c.height = h;
  c.row_step = w * c.point_step;
  c.sensor_origin.translation() = sensor.cast<double>();
  return *cloud::WithField(c, "amplitude", cloud::DataType::kFloat32, amplitude);
}

// Points of `strip` in the candidate that holds most of them.
size_t StripPointsFound(const Segmentation& seg, const std::vector<char>& strip) {
  size_t best = 0;
  for (const auto& o : seg.objects) {
    size_t n = 0;
    for (uint32_t i : o.indices) n += strip[i];
    best = std::max(best, n);
  }
  return best;
}

TEST(Segmentation, RangeCompensatedAmplitudeFindsAFlatObjectInTheTablePlane) {
  std::vector<char> strip;
  const cloud::PointCloud cloud = StripOnTable(&strip);
  SegmentationOptions o;
  o.min_cluster_points = 15;
  o.min_component_points = 5;
  auto seg = Segment(cloud, o);
  ASSERT_TRUE(seg.ok()) << seg.status();
  ASSERT_TRUE(seg->table_found);
  EXPECT_TRUE(seg->amplitude.used);
  // Compensated, the table's sigma is its noise: the strip stands out.
  EXPECT_LT(seg->amplitude.sigma, 0.1 * seg->amplitude.mean);
  EXPECT_GE(StripPointsFound(*seg, strip), 20u);  // Of 24.

  // Raw amplitude falls off ~3x across the table: sigma swamps the strip,
  // which is merged into the table (what the simulated silverware suffered).
  o.range_compensated_amplitude = false;
  auto raw = Segment(cloud, o);
  ASSERT_TRUE(raw.ok());
  EXPECT_GT(raw->amplitude.sigma, 0.2 * raw->amplitude.mean);  // ~26 % here.
  EXPECT_EQ(StripPointsFound(*raw, strip), 0u);
}

// The same table view with a 10 x 10 pixel glass seen by a TOF camera: two
// thirds of its pixels return light from the table behind it, displaced
// 10 cm farther (below the table) with low confidence (0.2 against the
// table's 0.9) and a third of the amplitude; the rest passed through and
// hit the table. No geometric method sees it (bln paper, Fig. 4).
// surface_height > 0: a third of the glass's pixels (those the light
// passed through) instead return from the glass surface itself, on their
// rays that far above the table, with the same low confidence.
cloud::PointCloud GlassOnTable(std::vector<char>* glass, float surface_height = 0) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 1);
  const Eigen::Vector3f sensor(0, -1.2f, 0.8f);
  const uint32_t w = 121, h = 81;
  cloud::Points points;
  std::vector<double> amplitude, confidence;
  glass->clear();
  for (uint32_t v = 0; v < h; ++v) {
    for (uint32_t u = 0; u < w; ++u) {
      Eigen::Vector3f p(0.01f * u - 0.6f, 0.01f * v - 0.4f,
                        0.001f * static_cast<float>(noise(rng)));
      const bool inside = u >= 55 && u < 65 && v >= 35 && v < 45;
      const bool displaced = inside && (u + v) % 3 != 0;
      const bool surface = inside && !displaced && surface_height > 0;
      double a = 0.5 / (p - sensor).squaredNorm() * (1 + 0.03 * noise(rng));
      if (displaced) {
        p += 0.1f * (p - sensor).normalized();
        a *= 0.3;
      }
      if (surface) {
        p += (surface_height / (sensor.z() - p.z())) * (sensor - p);
        a *= 0.3;
      }
      points.push_back(p);
      glass->push_back(displaced || surface);
      amplitude.push_back(a);
      confidence.push_back(displaced || surface ? 0.2 : 0.9);
    }
  }
  cloud::PointCloud c = cloud::FromPoints(points);
  c.width = w;
  c.height = h;
  c.row_step = w * c.point_step;
  c.sensor_origin.translation() = sensor.cast<double>();
  c = *cloud::WithField(c, "amplitude", cloud::DataType::kFloat32, amplitude);
  return *cloud::WithField(c, "confidence", cloud::DataType::kFloat32, confidence);
}

TEST(Segmentation, ALowConfidenceGlassPatchBecomesACandidate) {
  std::vector<char> glass;
  const cloud::PointCloud cloud = GlassOnTable(&glass);
  const size_t pixels = std::count(glass.begin(), glass.end(), 1);
  ASSERT_EQ(pixels, 66u);
  SegmentationOptions o;
  o.min_cluster_points = 15;
  o.min_component_points = 5;
  auto seg = Segment(cloud, o);
  ASSERT_TRUE(seg.ok()) << seg.status();
  ASSERT_TRUE(seg->table_found);
  ASSERT_EQ(seg->objects.size(), 1u);  // The glass only: no table pieces.
  size_t in_glass = 0;
  for (uint32_t i : seg->objects[0].indices) in_glass += glass[i];
  EXPECT_EQ(in_glass, pixels);                        // Every displaced return ...
  EXPECT_EQ(seg->objects[0].indices.size(), pixels);  // ... and nothing else.
  EXPECT_EQ(seg->roles[seg->objects[0].indices[0]], PointRole::kOutside);  // ~6 cm below.
  EXPECT_TRUE(seg->objects[0].low_confidence_region);
  // Its features say how it was seen: the categorizer's `appearance`.
  auto features = ComputeFeatures(cloud, *seg, {}, {});
  ASSERT_TRUE(features.ok()) << features.status();
  EXPECT_EQ((*features)[0].labels.at("appearance"), "low_confidence");
  EXPECT_TRUE(std::isfinite(seg->objects[0].ray_height));  // On by default.
  EXPECT_EQ((*features)[0].attributes.count("ray_height"), 1u);

  // The rays give the region a height as an attribute of its own;
  // max_height stays its points' (the displaced returns, below the table).
  auto rays = Segment(cloud, o);
  ASSERT_TRUE(rays.ok()) << rays.status();
  ASSERT_EQ(rays->objects.size(), 1u);
  const ObjectCandidate& region = rays->objects[0];
  ASSERT_TRUE(std::isfinite(region.ray_height));
  auto with_rays = ComputeFeatures(cloud, *rays, {}, {});
  ASSERT_TRUE(with_rays.ok()) << with_rays.status();
  const auto& a = (*with_rays)[0].attributes;
  EXPECT_EQ(a.at("ray_height"), region.ray_height);
  EXPECT_EQ(a.count("surface_height"), 0u);  // No return above the table.
  const auto points = cloud::ReadPoints(cloud);
  double max_height = -1e9;
  for (uint32_t i : region.indices)
    max_height = std::max<double>(max_height, rays->Height((*points)[i]));
  EXPECT_EQ(a.at("max_height"), max_height);
  EXPECT_LT(max_height, 0);  // Every return displaced below the table.
  o.low_confidence_ray_height = false;
  auto off = Segment(cloud, o);
  ASSERT_TRUE(off.ok()) << off.status();
  EXPECT_TRUE(std::isnan(off->objects[0].ray_height));
  auto without = ComputeFeatures(cloud, *off, {}, {});
  ASSERT_TRUE(without.ok()) << without.status();
  EXPECT_EQ((*without)[0].attributes.count("ray_height"), 0u);

  // Without it the glass is lost: its returns lie below the prism.
  o.low_confidence_share = 0;
  auto geometric = Segment(cloud, o);
  ASSERT_TRUE(geometric.ok());
  EXPECT_TRUE(geometric->objects.empty());

  o.low_confidence_share = 1.5;
  EXPECT_EQ(Segment(cloud, o).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Features, SurfaceHeightReadsTheGlassSurfaceReturns) {
  std::vector<char> glass;
  const cloud::PointCloud cloud = GlassOnTable(&glass, 0.08f);
  SegmentationOptions o;
  o.min_cluster_points = 15;
  o.min_component_points = 5;
  auto seg = Segment(cloud, o);
  ASSERT_TRUE(seg.ok()) << seg.status();
  ASSERT_EQ(seg->objects.size(), 1u);
  EXPECT_TRUE(seg->objects[0].low_confidence_region);
  auto features = ComputeFeatures(cloud, *seg, {}, {});
  ASSERT_TRUE(features.ok()) << features.status();
  const auto& a = (*features)[0].attributes;
  ASSERT_EQ(a.count("surface_height"), 1u);
  EXPECT_NEAR(a.at("surface_height"), 0.08, 0.005);
  EXPECT_EQ(a.count("facet_share"), 0u);  // Opaque objects only.
}

}  // namespace
}  // namespace percept::tabletop
