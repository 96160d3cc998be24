#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "core/kitchen/fixtures.h"
#include "core/kitchen/hinges.h"
#include "core/kitchen/semantic_map.h"
#include "tests/core/kitchen/synthetic.h"

namespace percept::kitchen {
namespace {

struct Segmented {
  PlaneDecomposition planes;
  std::vector<Region> regions;
};

// Planes of at least min_plane_points points and the regions grown on them.
absl::StatusOr<Segmented> PlanesAndRegions(const cloud::Points& points, int min_plane_points) {
  PlaneOptions po;
  po.min_plane_points = min_plane_points;
  auto planes = DecomposePlanes(points, po);
  if (!planes.ok()) return planes.status();
  auto regions = GrowRegions(points, *planes, RegionOptions{});
  if (!regions.ok()) return regions.status();
  return Segmented{*std::move(planes), *std::move(regions)};
}

// A 0.6 x 0.7 m door on y = 0 facing -y with a vertical handle bar 5 cm
// from its right edge (3.5 cm proud) and a knob near its top left.
cloud::Points Door(std::mt19937& rng) {
  cloud::Points p;
  testing::AddRectangle({0, 0, 0}, {0.6f, 0, 0}, {0, 0, 0.7f}, 0.005f, 0.001f, rng, &p);
  std::normal_distribution<float> n(0, 0.001f);
  for (float z = 0.3f; z <= 0.45f; z += 0.004f) {
    for (float a = 0; a < 3.1f; a += 0.4f) {
      p.emplace_back(0.55f + 0.008f * std::cos(a) + n(rng), -0.035f - 0.008f * std::sin(a), z);
    }
  }
  for (float r = 0; r <= 0.02f; r += 0.003f) {
    for (float a = 0; a < 6.28f; a += 0.3f) {
      p.emplace_back(0.1f + r * std::cos(a), -0.025f, 0.6f + r * std::sin(a));
    }
  }
  testing::AddRectangle({0, -2, 0}, {1, 0, 0}, {0, 0, 0.3f}, 0.05f, 0, rng, &p);
  return p;
}

TEST(Fixtures, FindsTheHandleAndTheKnobAndTheHingeOppositeTheHandle) {
  std::mt19937 rng(1);
  const cloud::Points points = Door(rng);
  auto seg = PlanesAndRegions(points, 500);
  ASSERT_TRUE(seg.ok()) << seg.status();
  ASSERT_EQ(seg->regions.size(), 1u);
  const Region& door = seg->regions[0];
  const RegionGeometry g = Describe(points, door);
  auto fixtures =
      FindFixtures(points, OffPlanePoints(points, seg->planes), door, g, 0, FixtureOptions{});
  ASSERT_EQ(fixtures.size(), 2u);
  const DetectedFixture* handle = nullptr;
  const DetectedFixture* knob = nullptr;
  for (const auto& f : fixtures) (f.kind == DetectedFixture::Kind::kHandle ? handle : knob) = &f;
  ASSERT_TRUE(handle && knob);
  EXPECT_NEAR(handle->position.x(), 0.55, 0.01);
  EXPECT_NEAR(handle->position.z(), 0.375, 0.01);
  EXPECT_NEAR(handle->size, 0.15, 0.01);
  EXPECT_GT(std::abs(handle->axis.z()), 0.99);
  EXPECT_NEAR(knob->position.x(), 0.1, 0.005);
  EXPECT_NEAR(knob->position.z(), 0.6, 0.005);
  EXPECT_NEAR(knob->size, 0.04, 0.006);
  auto hinge = EstimateHinge(g, door.normal, {handle}, 0, 0.02);
  ASSERT_TRUE(hinge.has_value());
  EXPECT_EQ(hinge->side, "left");  // Handle on the viewer's right.
  EXPECT_NEAR(hinge->point.x(), 0.0, 0.01);
  EXPECT_NEAR(hinge->point.y(), 0.02, 0.005);
  EXPECT_GT(std::abs(hinge->axis.z()), 0.99);
  EXPECT_FALSE(EstimateHinge(g, door.normal, {knob}, 0).has_value());
}

// A handle bar as the registered scans see it: its front half all round,
// 8 mm radius, 3 mm range noise - its points spread about the axis by the
// radius plus the noise. Under PCL's default RMSAC pretest (10 % of the
// points, all inliers) the bar almost never got a model; the T(1,1) pretest
// and a 12 mm inlier distance find every one (the old 8 mm with PCL's
// pretest: 3 of these 8).
int HandlesFound(uint32_t seed, const FixtureOptions& options) {
  std::mt19937 rng(seed);
  cloud::Points p;
  testing::AddRectangle({0, 0, 0}, {0.6f, 0, 0}, {0, 0, 0.2f}, 0.005f, 0.001f, rng, &p);
  std::normal_distribution<float> n(0, 0.003f);
  std::uniform_real_distribution<float> angle(0, 3.14159f), along(0.2f, 0.45f);
  for (int k = 0; k < 250; ++k) {
    const float a = angle(rng), r = 0.008f + n(rng);
    p.emplace_back(along(rng), -0.035f - r * std::sin(a), 0.1f + r * std::cos(a));
  }
  auto seg = PlanesAndRegions(p, 500);
  EXPECT_TRUE(seg.ok() && seg->regions.size() == 1);
  if (!seg.ok() || seg->regions.size() != 1) return 0;
  const Region& front = seg->regions[0];
  int handles = 0;
  for (const auto& f :
       FindFixtures(p, OffPlanePoints(p, seg->planes), front, Describe(p, front), 0, options)) {
    handles += f.kind == DetectedFixture::Kind::kHandle && std::abs(f.size - 0.25f) < 0.03f &&
               std::abs(f.position.x() - 0.325f) < 0.02f &&
               std::abs(f.position.z() - 0.1f) < 0.005f;
  }
  return handles;
}

// The hinge is on an edge parallel to the handle's bar (along_handle): a
// wall cupboard's vertical bar 6 cm above the bottom edge of a face that
// also holds 0.2 m of the next door (the right edge 0.25 m away) still
// gives a left hinge; the paper's nearest-of-four-edges rule gives "top". A
// horizontal bar 3 cm from the left edge of a flap gives a bottom hinge
// (the four-edge rule: "right").
TEST(Hinges, AreOnAnEdgeParallelToTheHandleBar) {
  RegionGeometry g;
  g.u = Eigen::Vector3f::UnitX();
  g.v = Eigen::Vector3f::UnitZ();
  g.u_min = 0, g.u_max = 0.8f, g.v_min = 1.45f, g.v_max = 2.15f;
  const Eigen::Vector3f normal = -Eigen::Vector3f::UnitY();  // Facing the viewer at -y.
  DetectedFixture bar;
  bar.kind = DetectedFixture::Kind::kHandle;
  bar.position = {0.55f, -0.04f, 1.51f};
  bar.axis = Eigen::Vector3f::UnitZ();
  bar.size = 0.14f;
  auto along = EstimateHinge(g, normal, {&bar}, 3, 0.02);
  ASSERT_TRUE(along.has_value());
  EXPECT_EQ(along->side, "left");
  EXPECT_EQ(along->region, 3);
  EXPECT_FLOAT_EQ(along->point.x(), 0.0f);
  EXPECT_FLOAT_EQ(along->point.y(), 0.02f);
  EXPECT_FLOAT_EQ(along->point.z(), 1.8f);
  EXPECT_FLOAT_EQ(std::abs(along->axis.z()), 1.0f);
  auto four = EstimateHinge(g, normal, {&bar}, 3, 0.02, /*along_handle=*/false);
  ASSERT_TRUE(four.has_value());
  EXPECT_EQ(four->side, "top");
  DetectedFixture flap = bar;
  flap.position = {0.08f, -0.04f, 2.0f};
  flap.axis = Eigen::Vector3f::UnitX();
  auto bottom = EstimateHinge(g, normal, {&flap}, 3, 0.02);
  ASSERT_TRUE(bottom.has_value());
  EXPECT_EQ(bottom->side, "bottom");
  EXPECT_FLOAT_EQ(bottom->point.z(), 1.45f);
  EXPECT_FLOAT_EQ(std::abs(bottom->axis.x()), 1.0f);
  EXPECT_EQ(EstimateHinge(g, normal, {&flap}, 3, 0.02, false)->side, "right");
}

TEST(Fixtures, HandleBarsSeenAllRoundWithScanNoiseAreFound) {
  FixtureOptions before;  // Session 5: PCL's pretest, 8 mm.
  before.pretest_points = 0;
  before.line_distance = 0.008;
  int found = 0, found_before = 0;
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    found += HandlesFound(seed, FixtureOptions{});
    found_before += HandlesFound(seed, before);
  }
  EXPECT_EQ(found, 8);
  EXPECT_LE(found_before, 4);
}

// A counter's lip 2 cm in front of a door's top edge, as long as the door
// is wide, fits a bar; it is an edge, not a handle (max_handle_span).
TEST(Fixtures, ABarSpanningTheWholeFaceIsNoHandle) {
  std::mt19937 rng(3);
  cloud::Points p;
  testing::AddRectangle({0, 0, 0}, {0.6f, 0, 0}, {0, 0, 0.7f}, 0.005f, 0.001f, rng, &p);
  testing::AddRectangle({-0.01f, -0.03f, 0.65f}, {0.62f, 0, 0}, {0, 0, 0.015f}, 0.004f, 0.001f, rng,
                        &p);
  testing::AddRectangle({0, -2, 0}, {1, 0, 0}, {0, 0, 0.3f}, 0.05f, 0, rng, &p);
  auto seg = PlanesAndRegions(p, 2000);
  ASSERT_TRUE(seg.ok()) << seg.status();
  const Region* door = nullptr;
  for (const auto& r : seg->regions) {
    if (std::abs(r.normal.y()) > 0.9f && std::abs(r.d) < 0.01f) door = &r;
  }
  ASSERT_NE(door, nullptr);
  const RegionGeometry g = Describe(p, *door);
  auto handles = [&](const FixtureOptions& o) {
    int n = 0;
    for (const auto& f : FindFixtures(p, OffPlanePoints(p, seg->planes), *door, g, 0, o))
      n += f.kind == DetectedFixture::Kind::kHandle;
    return n;
  };
  FixtureOptions unlimited;
  unlimited.max_handle_span = 10;
  EXPECT_EQ(handles(unlimited), 1);
  EXPECT_EQ(handles(FixtureOptions{}), 0);
}

// The level-2 features beyond Table III: an oven-like face (one long
// horizontal bar) and a door (one short vertical bar) have the same Table III
// features up to the distance, but differ in horizontal handles and the
// longest bar; a carcass side across the fronts has facing ~0.
TEST(FurnitureFeatures, HandleOrientationLengthAndFacingTellAppliancesAndSides) {
  RegionGeometry g;
  g.centroid = {0.3f, 0, 0.4f};
  g.u = Eigen::Vector3f::UnitX();
  g.v = Eigen::Vector3f::UnitZ();
  g.u_min = 0;
  g.u_max = 0.6f;
  g.v_min = 0;
  g.v_max = 0.75f;
  const Eigen::Vector3f normal = -Eigen::Vector3f::UnitY();
  DetectedFixture oven_bar, door_bar, knob;
  oven_bar.position = {0.3f, -0.035f, 0.7f};
  oven_bar.axis = Eigen::Vector3f::UnitX();
  oven_bar.size = 0.45f;
  door_bar.position = {0.55f, -0.035f, 0.64f};
  door_bar.axis = Eigen::Vector3f::UnitZ();
  door_bar.size = 0.15f;
  knob.kind = DetectedFixture::Kind::kKnob;
  knob.position = {0.1f, -0.03f, 0.375f};
  const FixtureSummary oven = SummarizeFixtures(g, normal, {oven_bar}, 2.0);
  EXPECT_EQ(oven.handles, 1);
  EXPECT_EQ(oven.horizontal_handles, 1);
  EXPECT_NEAR(oven.longest_handle, 0.45, 1e-6);
  EXPECT_NEAR(oven.min_distance, 0.325, 1e-5);
  const FixtureSummary door = SummarizeFixtures(g, normal, {door_bar, knob}, 2.0);
  EXPECT_EQ(door.handles, 1);
  EXPECT_EQ(door.knobs, 1);
  EXPECT_EQ(door.horizontal_handles, 0);
  EXPECT_NEAR(door.longest_handle, 0.15, 1e-6);
  EXPECT_NEAR(door.min_distance, 0.2, 1e-5);  // The knob.
  const FixtureSummary bare = SummarizeFixtures(g, normal, {}, 2.0);
  EXPECT_EQ(bare.handles + bare.knobs + bare.horizontal_handles, 0);
  EXPECT_EQ(bare.min_distance, 2.0);
  const auto f = FurnitureFeatures(g, oven, 0.0);
  ASSERT_EQ(f.size(), static_cast<size_t>(kFurnitureFeatures));
  EXPECT_NEAR(f[0], 0.75, 1e-6);
  EXPECT_NEAR(f[1], 0.6, 1e-6);
  EXPECT_EQ(f[5], 1);
  EXPECT_NEAR(f[6], 0.45, 1e-6);
  EXPECT_EQ(f[7], 0);
  // Dominant normal: three fronts facing -y outweigh one side facing +x.
  Segmentation seg;
  for (int k = 0; k < 4; ++k) {
    Region r;
    r.normal = k < 3 ? Eigen::Vector3f(0, -1, 0) : Eigen::Vector3f(1, 0, 0);
    r.points.resize(k < 3 ? 1000 : 2500);
    seg.regions.push_back(r);
  }
  const Eigen::Vector3f dominant = DominantNormal(seg, {0, 1, 2, 3});
  EXPECT_GT(std::abs(dominant.y()), 0.99f);
  EXPECT_LT(std::abs(seg.regions[3].normal.dot(dominant)), 0.01f);
  EXPECT_GT(std::abs(DominantNormal(seg, {3}).x()), 0.99f);
}

// The four oriented lines (section V-A): a door region cut 3 cm short of
// its right edge (as the gap stoppers do) gets that edge back from the
// carcass seen through the gap behind it, and its left edge from its own
// boundary points.
TEST(FaceRectangle, EdgesComeFromTheGapBehindTheFaceOrTheRegionBoundary) {
  std::mt19937 rng(2);
  cloud::Points points = Door(rng);
  std::normal_distribution<float> n(0, 0.001f);
  for (float z = 0.02f; z < 0.68f; z += 0.005f) {
    for (float x = 0.601f; x < 0.604f; x += 0.0015f) points.emplace_back(x, 0.02f + n(rng), z);
  }
  auto seg = PlanesAndRegions(points, 500);
  ASSERT_TRUE(seg.ok()) << seg.status();
  ASSERT_EQ(seg->regions.size(), 1u);
  const Region& door = seg->regions[0];
  RegionGeometry cut = Describe(points, door);
  const bool u_along_x = cut.u.x() > 0;
  ASSERT_GT(std::abs(cut.u.x()), 0.99f);
  // The right edge (x = 0.6) cut 3 cm short.
  (u_along_x ? cut.u_max : cut.u_min) += u_along_x ? -0.03f : 0.03f;
  const RegionGeometry r = FaceRectangle(points, OffPlanePoints(points, seg->planes), door, cut);
  const float right = u_along_x ? r.u_max : -r.u_min, left = u_along_x ? r.u_min : -r.u_max;
  EXPECT_NEAR(right, 0.6025, 0.004);
  EXPECT_NEAR(left, 0.0, 0.006);
  EXPECT_NEAR(r.v_min, 0.0, 0.006);
  EXPECT_NEAR(r.v_max, 0.7, 0.006);
  // Without any evidence the extents stay.
  Region bare = door;
  bare.boundary.clear();
  const RegionGeometry same = FaceRectangle(points, {}, bare, cut);
  EXPECT_EQ(same.u_min, cut.u_min);
  EXPECT_EQ(same.u_max, cut.u_max);
}

// The region's own boundary counts as a side's evidence only in the outer
// own_share of the face: on a 0.6 x 0.7 m face whose real bottom outline is
// seen sparsely (every 3 cm), the dense outline of a handle shadow's hole at
// v = 0.25 (beyond 0.25 x 0.7 = 0.175) does not move the bottom edge up,
// while a joint to a merged piece at u = 0.48 (0.12 from the right side,
// within 0.15) still gives the right edge. With own_share 0.5 the shadow
// wins (the bottom edge at 0.25).
TEST(FaceRectangle, OwnBoundaryCountsOnlyNearTheSide) {
  cloud::Points points;
  Region face;
  face.orientation = Orientation::kVertical;
  face.normal = -Eigen::Vector3f::UnitY();
  face.d = 0;
  auto add = [&](float x, float z) {
    face.boundary.push_back(static_cast<uint32_t>(points.size()));
    points.emplace_back(x, 0, z);
  };
  for (float x = 0; x <= 0.6f; x += 0.03f) add(x, 0);           // Bottom, sparse.
  for (float x = 0; x <= 0.6f; x += 0.03f) add(x, 0.7f);        // Top, sparse.
  for (float z = 0.03f; z < 0.7f; z += 0.03f) add(0, z);        // Left, sparse.
  for (float z = 0.03f; z < 0.7f; z += 0.03f) add(0.6f, z);     // Right, sparse.
  for (float x = 0.2f; x <= 0.4f; x += 0.0025f) add(x, 0.25f);  // Shadow top.
  for (float z = 0.13f; z < 0.57f; z += 0.005f) add(0.48f, z);  // Joint.
  RegionGeometry g;
  g.u = Eigen::Vector3f::UnitX();
  g.v = Eigen::Vector3f::UnitZ();
  g.u_min = 0, g.u_max = 0.6f, g.v_min = 0, g.v_max = 0.7f;
  const RegionGeometry r = FaceRectangle(points, {}, face, g);
  EXPECT_NEAR(r.v_min, 0.0f, 1e-4f);
  EXPECT_NEAR(r.v_max, 0.7f, 1e-4f);
  EXPECT_NEAR(r.u_min, 0.0f, 1e-4f);
  EXPECT_NEAR(r.u_max, 0.48f, 1e-4f);
  RectangleOptions half;
  half.own_share = 0.5;
  const RegionGeometry h = FaceRectangle(points, {}, face, g, half);
  EXPECT_NEAR(h.v_min, 0.25f, 1e-4f);
  EXPECT_NEAR(h.u_max, 0.48f, 1e-4f);
}

// A model with all weights zero: every horizontal region is a floor (the
// first label wins ties), so a scan has a floor and never a ceiling.
KitchenModel ZeroModel() {
  return KitchenModel(Crf(HorizontalLabels(), kHorizontalFeatures),
                      Crf(VerticalLabels(), kVerticalFeatures),
                      Crf(FurnitureLabels(), kFurnitureFeatures), MapOptions{});
}

TEST(BuildMap, WithoutACeilingLeavesVerticalRegionsUnlabeledAndSaysWhy) {
  const cloud::Points room = testing::BoxRoom({4, 3, 2.5f}, 0.02f, 0.002f, 2, true, false);
  auto map = BuildMap(ZeroModel(), room);
  ASSERT_TRUE(map.ok()) << map.status();
  // A 2 cm grid is a sparse scan (MapOptions::sparse_spacing 1 cm): said first.
  ASSERT_EQ(map->warnings.size(), 2u);
  EXPECT_NE(map->warnings[0].find("sparse scan (point spacing 2.0 cm)"), std::string::npos)
      << map->warnings[0];
  EXPECT_NE(map->warnings[1].find("no ceiling"), std::string::npos) << map->warnings[1];
  int vertical = 0;
  for (const auto& r : map->regions) {
    if (r.region.orientation == Orientation::kVertical) {
      ++vertical;
      EXPECT_TRUE(r.label.empty());
    }
  }
  EXPECT_EQ(vertical, 4);
  // Vertical points carry no label; floor points are floor.
  int floor = 0, unlabeled = 0;
  for (int32_t l : map->point_labels) (l == MapClassIndex("floor") ? floor : unlabeled) += l >= -1;
  EXPECT_GT(floor, 20000);
  EXPECT_GT(unlabeled, 4 * 20000);
}

// A vertical region of `points` points whose normal is `deg` degrees from -y
// about Z.
Region VerticalRegion(double deg, int points) {
  Region r;
  r.orientation = Orientation::kVertical;
  const double a = deg * std::numbers::pi / 180;
  r.normal = Eigen::Vector3f(static_cast<float>(std::sin(a)), static_cast<float>(-std::cos(a)), 0);
  r.points.resize(points);
  return r;
}

TEST(DropObliqueRegions, DropsVerticalCutsAFewDegreesOffTheFrontsOnly) {
  std::vector<Region> regions = {VerticalRegion(0, 5000),    // the row of fronts
                                 VerticalRegion(90, 800),    // a carcass side
                                 VerticalRegion(4.7, 300),   // a cut through the fronts
                                 VerticalRegion(-8, 200),    // another
                                 VerticalRegion(1.5, 400),   // a front, slightly off
                                 VerticalRegion(94.5, 250),  // a cut, modulo 90
                                 VerticalRegion(30, 600)};   // a diagonal unit
  Region floor;
  floor.points.resize(9000);
  regions.push_back(floor);
  const std::vector<Region> kept = DropObliqueRegions(regions, 3, 15);
  std::vector<size_t> sizes;
  for (const Region& r : kept) sizes.push_back(r.points.size());
  EXPECT_EQ(sizes, (std::vector<size_t>{5000, 800, 400, 600, 9000}));
  EXPECT_EQ(DropObliqueRegions(regions, 3, 3).size(), regions.size());  // Disabled.
  EXPECT_TRUE(DropObliqueRegions({}, 3, 15).empty());
  // The direction comes from the points: with the cuts in the majority they are the axis.
  std::vector<Region> mostly_cut = {VerticalRegion(0, 100), VerticalRegion(4.7, 3000)};
  EXPECT_EQ(DropObliqueRegions(mostly_cut, 3, 15).front().points.size(), 3000u);
  MapOptions o;
  o.oblique_max_deg = 50;
  EXPECT_FALSE(o.Validate().ok());
  o.oblique_max_deg = 15;
  o.oblique_min_deg = -1;
  EXPECT_FALSE(o.Validate().ok());
}

TEST(MapOptions, ParametersRoundTripAndNameBadKeys) {
  MapOptions o;
  o.planes.coarse_cell = 0.07;
  o.crf.l2 = 0.5;
  auto back = MapOptions::FromParameters(o.ToParameters());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->planes.coarse_cell, 0.07);
  EXPECT_EQ(back->crf.l2, 0.5);
  auto bad = MapOptions::FromParameters({{"planes.nope", "1"}});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("planes.nope"), std::string::npos);
  EXPECT_FALSE(MapOptions::FromParameters({{"crf.l2", "-1"}}).ok());
  EXPECT_FALSE(MapOptions::FromParameters({{"crf.l2", "x"}}).ok());
}

TEST(TrainModel, RejectsMismatchedLabelsAndScansWithoutFloorAndCeiling) {
  TrainingScan scan{testing::BoxRoom({4, 3, 2.5f}, 0.03f, 0.002f, 3), {}, "room"};
  EXPECT_EQ(TrainModel({scan}, MapOptions{}).status().code(), absl::StatusCode::kInvalidArgument);
  scan.classes.assign(scan.points.size(), MapClassIndex("wall"));
  auto model = TrainModel({scan}, MapOptions{});
  ASSERT_FALSE(model.ok());
  EXPECT_NE(model.status().message().find("floor and a ceiling"), std::string::npos);
}

}  // namespace
}  // namespace percept::kitchen
