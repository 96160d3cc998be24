// An object's components from amplitude regions and shape (bln paper,
// section V, Fig. 5), the height of a low-confidence region from its rays,
// and the cap on component relations (VI-A), with exact numbers.
#include "core/tabletop/components.h"

#include <gtest/gtest.h>
#include <cmath>
#include <numeric>

#include "core/tabletop/features.h"
#include "core/tabletop/low_confidence.h"

namespace percept::tabletop {
namespace {

// A w x h image of points; every pixel is in the candidate.
struct Image {
  uint32_t w = 0, h = 0;
  cloud::Points points;
  std::vector<PointRole> roles;
  std::vector<int32_t> region;
  std::vector<uint32_t> candidate;
  RegionImage View() const { return {w, h, &points, &roles, &region}; }
};

// A flat 10 x 4 patch (1 cm pixels): columns 0-5 amplitude region 0, 6-9
// region 1; pixels (5, 0) and (5, 1) a region 2 of two points; pixel (0, 3)
// `near`, the rest `outside`.
Image TwoRegionPatch() {
  Image im;
  im.w = 10, im.h = 4;
  for (uint32_t y = 0; y < im.h; ++y) {
    for (uint32_t x = 0; x < im.w; ++x) {
      im.points.emplace_back(0.01f * x, 0.01f * y, 0.1f);
      im.roles.push_back(x == 0 && y == 3 ? PointRole::kNear : PointRole::kOutside);
      im.region.push_back(x == 5 && y < 2 ? 2 : x < 6 ? 0 : 1);
    }
  }
  im.candidate.resize(im.points.size());
  std::iota(im.candidate.begin(), im.candidate.end(), 0u);
  return im;
}

TEST(Components, OneComponentPerAmplitudeRegionSmallRegionsJoinTheirNeighbour) {
  const Image im = TwoRegionPatch();
  PartOptions o;
  o.min_points = 5;
  std::vector<uint32_t> rest;
  const auto c = RegionComponents(im.View(), im.candidate, o, &rest);
  ASSERT_EQ(c.size(), 2u);
  // Region 0: 24 pixels less the near one and the two of region 2, which
  // the fill from region 0 reaches first (its seeds are queued first).
  EXPECT_EQ(c[0].indices.size(), 23u);
  EXPECT_EQ(c[1].indices.size(), 16u);  // Region 1.
  EXPECT_EQ(c[0].role, PointRole::kOutside);
  EXPECT_TRUE(std::find(c[0].indices.begin(), c[0].indices.end(), 5u) != c[0].indices.end());
  EXPECT_EQ(rest, (std::vector<uint32_t>{30}));  // The lone near pixel (0, 3).

  o.by_region = false;  // Role and connectivity only: one outside component.
  const auto one = RegionComponents(im.View(), im.candidate, o, &rest);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].indices.size(), 39u);
  EXPECT_EQ(rest.size(), 1u);
}

TEST(Components, ASmoothSplitSeparatesTheFacesOfACorner) {
  // One amplitude region folded at 90 degrees: a horizontal face (rows 0-4)
  // and a vertical one (rows 5-9), 1 cm pixels, 8 columns.
  Image im;
  im.w = 8, im.h = 10;
  for (uint32_t y = 0; y < im.h; ++y) {
    for (uint32_t x = 0; x < im.w; ++x) {
      im.points.emplace_back(0.01f * x, y < 5 ? 0.01f * y : 0.04f,
                             y < 5 ? 0.1f : 0.1f - 0.01f * (y - 4));
      im.roles.push_back(PointRole::kOutside);
      im.region.push_back(0);
    }
  }
  im.candidate.resize(im.points.size());
  std::iota(im.candidate.begin(), im.candidate.end(), 0u);
  PartOptions o;
  o.min_points = 5;
  std::vector<uint32_t> rest;
  EXPECT_EQ(RegionComponents(im.View(), im.candidate, o, &rest).size(), 1u);  // No shape split.
  o.smooth_deg = 25;
  const auto c = RegionComponents(im.View(), im.candidate, o, &rest);
  // Rows 0-3 and 5-9 hold flat windows; the crease row 4's 5 x 5 windows
  // mix both faces (normals ~45 degrees off each), so it is a part of its own.
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].indices.size(), 40u);  // The vertical face, rows 5-9.
  EXPECT_EQ(c[0].indices.front(), 40u);
  EXPECT_EQ(c[1].indices.size(), 32u);  // The horizontal face, rows 0-3.
  EXPECT_EQ(c[2].indices.size(), 8u);   // The crease.
  // With components of at least 10 points the crease row is filled from the
  // face found first (the horizontal one): two faces of 40.
  o.min_points = 10;
  const auto faces = RegionComponents(im.View(), im.candidate, o, &rest);
  ASSERT_EQ(faces.size(), 2u);
  EXPECT_EQ(faces[0].indices.size(), 40u);
  EXPECT_EQ(faces[0].indices.front(), 0u);
  EXPECT_EQ(faces[0].indices.back(), 39u);
  EXPECT_EQ(faces[1].indices.size(), 40u);
  EXPECT_TRUE(rest.empty());
}

// A found table, the plane z = 0.
Segmentation TableAtZeroZ() {
  Segmentation seg;
  seg.table_found = true;
  seg.normal = Eigen::Vector3f::UnitZ();
  seg.d = 0;
  return seg;
}

TEST(LowConfidence, RayHeightReadsTheSilhouetteNotTheDisplacedPoints) {
  // A table z = 0 seen from (0, -1, 1); a 21-pixel column silhouette of an
  // object standing at y = 0, heights 0 .. 0.20 m, every return displaced
  // 10 cm farther along its ray (below the table, as a glass's).
  const Segmentation seg = TableAtZeroZ();
  const Eigen::Vector3f viewpoint(0, -1, 1);
  cloud::Points points;
  std::vector<uint32_t> region;
  for (int k = 0; k <= 20; ++k) {
    const Eigen::Vector3f s(0, 0, 0.01f * k);
    points.push_back(s + 0.1f * (s - viewpoint).normalized());
    region.push_back(static_cast<uint32_t>(k));
  }
  // Foot: the third-nearest crossing (rank 21 / 10 = 2), the ray through
  // height 0.02, which meets the table at y = 1 / 0.98 - 1. The column has
  // no width, so the cut plane is y = foot; the cut of the ray through
  // height z is 1 - (1 / 0.98)(1 - z), and the 98th percentile is rank 20,
  // z = 0.20.
  EXPECT_NEAR(RayHeight(points, region, seg, viewpoint), 1 - 0.80 / 0.98, 1e-5);
  // The displaced top point itself lies 6 cm lower: 0.2 - 0.1 * 0.8 / |(0, 1, -0.8)|.
  EXPECT_NEAR(points.back().z(), 0.2 - 0.08 / std::sqrt(1.64), 1e-5);
  EXPECT_TRUE(std::isnan(RayHeight(points, {0, 1}, seg, viewpoint)));  // Too few rays.
}

TEST(LowConfidence, RayHeightCutsAtTheAxisHalfTheWidthBehindTheFoot) {
  // The same table and viewpoint; a 10 cm wide silhouette: 11 columns
  // x = -0.05 .. 0.05 of 21 pixels each, every pixel on the plane y = 0,
  // heights 0 .. 0.20 m. The foot (rank 231 / 10 = 23) is a crossing of the
  // row z = 0.02, at y = 1 / 0.98 - 1 (ignoring its 0.6 degree turn off the
  // y axis). Cut there, the outer columns (the 5th and 95th percentiles) lie
  // 0.1 / 0.98 apart, so the rays are cut 0.05 / 0.98 behind the foot, at a
  // distance 1.05 / 0.98 from the viewpoint along y; the top row z = 0.2
  // gives 1 - 0.8 (1.05 / 0.98).
  const Segmentation seg = TableAtZeroZ();
  const Eigen::Vector3f viewpoint(0, -1, 1);
  cloud::Points points;
  std::vector<uint32_t> region;
  for (int c = -5; c <= 5; ++c) {
    for (int k = 0; k <= 20; ++k) {
      points.emplace_back(0.01f * c, 0, 0.01f * k);
      region.push_back(static_cast<uint32_t>(points.size() - 1));
    }
  }
  EXPECT_NEAR(RayHeight(points, region, seg, viewpoint), 1 - 0.8 * 1.05 / 0.98, 1e-4);
}

TEST(Features, MaxRelationsKeepsTheLargestOtherComponents) {
  // Four components of 30, 20, 10 and 6 points at heights 0.10, 0.05, 0.15
  // and 0.30 m, 50 cm in front of a sensor at the origin looking along +y.
  cloud::Points points;
  Segmentation seg;
  seg.table_found = true;
  seg.normal = Eigen::Vector3f::UnitZ();
  seg.d = 0;
  ObjectCandidate object;
  const int sizes[] = {30, 20, 10, 6};
  const float heights[] = {0.10f, 0.05f, 0.15f, 0.30f};
  for (int c = 0; c < 4; ++c) {
    Component comp;
    comp.role = PointRole::kOutside;
    for (int k = 0; k < sizes[c]; ++k) {
      comp.indices.push_back(static_cast<uint32_t>(points.size()));
      points.emplace_back(0.002f * k, 0.5f, heights[c]);
    }
    object.components.push_back(comp);
    object.indices.insert(object.indices.end(), comp.indices.begin(), comp.indices.end());
  }
  seg.objects.push_back(object);
  seg.roles.assign(points.size(), PointRole::kOutside);
  const cloud::PointCloud cloud = cloud::FromPoints(points);
  FeatureOptions o;
  auto all = ComputeFeatures(cloud, seg, {}, o);
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ((*all)[0].relations.size(), 3u);
  o.max_relations = 2;
  auto two = ComputeFeatures(cloud, seg, {}, o);
  ASSERT_TRUE(two.ok());
  const auto& r = (*two)[0].relations;
  ASSERT_EQ(r.size(), 2u);  // To the 20- and 10-point components; the 6-point one dropped.
  EXPECT_EQ(r[0].first, 0);
  EXPECT_EQ(r[0].second, 1);
  EXPECT_EQ(r[0].level, "above");  // 0.10 against 0.05.
  EXPECT_EQ(r[1].second, 2);
  EXPECT_EQ(r[1].level, "below");  // 0.10 against 0.15.
  EXPECT_EQ(r[0].depth, "same");
  o.max_relations = -1;
  EXPECT_EQ(ComputeFeatures(cloud, seg, {}, o).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::tabletop
