#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/kitchen/octree.h"
#include "core/kitchen/planes.h"
#include "core/kitchen/regions.h"
#include "tests/core/kitchen/synthetic.h"

namespace percept::kitchen {
namespace {

// Equation (3): with the first sample anywhere and the other two in the
// first one's cell at a random level, all three land on a plane of n of N
// points with probability about n / (4 N d), against (n / N)^3 uniformly.
TEST(LocalizedSampling, BeatsUniformSamplingAsEquationThreePredicts) {
  std::mt19937 rng(3);
  cloud::Points points;
  testing::AddRectangle({1, 1, 2}, {1, 0, 0}, {0, 1, 0}, 0.01f, 0.001f, rng, &points);
  const size_t n = points.size();
  std::uniform_real_distribution<float> u(0, 4);
  for (size_t k = 0; k < 9 * n; ++k) points.emplace_back(u(rng), u(rng), u(rng));
  const size_t total = points.size();
  std::vector<uint32_t> all(total);
  for (size_t i = 0; i < total; ++i) all[i] = static_cast<uint32_t>(i);
  const int depth = 8;
  const LinearOctree tree = LinearOctree::Build(points, all, depth);
  auto on_plane = [&](uint32_t rank) { return tree.order()[rank] < n; };
  std::mt19937_64 sampler(5);
  int local_hits = 0, local_draws = 0, uniform_hits = 0;
  const int trials = 200000;
  for (int t = 0; t < trials; ++t) {
    std::array<uint32_t, 3> s;
    if (SampleLocalized(tree.index(), 1, sampler, &s)) {
      ++local_draws;
      local_hits += on_plane(s[0]) && on_plane(s[1]) && on_plane(s[2]);
    }
    std::uniform_int_distribution<uint32_t> pick(0, static_cast<uint32_t>(total - 1));
    uniform_hits += pick(sampler) < n && pick(sampler) < n && pick(sampler) < n;
  }
  const double share = static_cast<double>(n) / total;
  const double local = static_cast<double>(local_hits) / local_draws;
  const double uniform = static_cast<double>(uniform_hits) / trials;
  const double predicted = share / (4 * depth);
  EXPECT_NEAR(uniform, share * share * share, 0.0005);
  EXPECT_GT(local, predicted);    // Equation (3) is a lower estimate.
  EXPECT_GT(local, 5 * uniform);  // The factor (1 / 4d) (N / n)^2 = 3.1 here, and more.
}

TEST(MortonIndex, CellRangesHoldExactlyTheCellsPoints) {
  cloud::Points points = {
      {0.1f, 0.1f, 0.1f}, {0.9f, 0.9f, 0.9f}, {0.12f, 0.1f, 0.1f}, {0.6f, 0.1f, 0.1f}};
  const LinearOctree tree = LinearOctree::Build(points, {0, 1, 2, 3}, 3);
  // The rank of point 0 and its level-1 cell (the octant x, y, z < 0.5).
  size_t rank = 0;
  while (tree.order()[rank] != 0) ++rank;
  const auto [begin, end] = tree.index().CellRange(rank, 1);
  std::vector<uint32_t> members(tree.order().begin() + begin, tree.order().begin() + end);
  std::sort(members.begin(), members.end());
  EXPECT_EQ(members, (std::vector<uint32_t>{0, 2}));
  EXPECT_EQ(tree.index().CellRange(rank, 0), (std::pair<size_t, size_t>{0, 4}));
}

TEST(DecomposePlanes, BoxRoomYieldsExactlySixPlanes) {
  const cloud::Points room = testing::BoxRoom({4, 3, 2.5f}, 0.02f, 0.002f, 1);
  auto d = DecomposePlanes(room, PlaneOptions{});
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->planes.size(), 6u);
  int horizontal = 0;
  size_t assigned = 0;
  for (const Plane& p : d->planes) {
    horizontal += p.orientation == Orientation::kHorizontal;
    assigned += p.inliers.size();
  }
  EXPECT_EQ(horizontal, 2);
  EXPECT_GT(assigned, room.size() * 98 / 100);
  // The plain RANSAC baseline finds the same six.
  auto r = DecomposePlanesRansac(room, PlaneOptions{});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->planes.size(), 6u);
  EXPECT_EQ(MatchPlanes(*d, *r, 1000).matched, 6);
}

// A second-round plane that repeats a first-round one (within 3 degrees,
// offsets compared at the origin) joins it only with its points that lie
// within point_distance of the first plane. B, 2.5 degrees off A about the
// z axis through the origin, is dropped as a repeat of A in round 1 and
// found again on the leftovers in round 2; its points are 1.7-5.2 cm off A
// and stay off the planes (before, all 8181 joined A).
TEST(DecomposePlanes, ARepeatedPlaneGivesTheFirstOnlyPointsNearIt) {
  std::mt19937 rng(3);
  cloud::Points points;
  testing::AddRectangle({-1.6f, 0, 0}, {1.4f, 0, 0}, {0, 0, 1}, 0.01f, 0.001f, rng, &points);
  const size_t a_points = points.size();
  const float t = std::tan(2.5f * static_cast<float>(M_PI) / 180);
  testing::AddRectangle({0.4f, -0.4f * t, 0}, {0.8f, -0.8f * t, 0}, {0, 0, 1}, 0.01f, 0.001f, rng,
                        &points);
  PlaneOptions o;
  auto d = DecomposePlanes(points, o);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->planes.size(), 1u);
  const Plane& plane = d->planes[0];
  int far = 0;
  for (uint32_t i : plane.inliers) far += std::abs(plane.Distance(points[i])) > o.point_distance;
  EXPECT_EQ(far, 0);
  EXPECT_EQ(plane.inliers.size(), a_points);
  int free_b = 0;
  for (size_t i = a_points; i < points.size(); ++i) free_b += d->plane_of_point[i] < 0;
  EXPECT_EQ(free_b, static_cast<int>(points.size() - a_points));
}

TEST(DecomposePlanes, RejectsBadInput) {
  EXPECT_EQ(DecomposePlanes({}, PlaneOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  cloud::Points nan(1000, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_EQ(DecomposePlanes(nan, PlaneOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  PlaneOptions bad;
  bad.coarse_cell = 0;
  EXPECT_EQ(DecomposePlanes(testing::BoxRoom({2, 2, 2}, 0.05f, 0, 1), bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(GrowRegions, SplitsCoplanarPatchesAndKeepsWholeOnes) {
  std::mt19937 rng(2);
  cloud::Points p;
  // Two coplanar 0.5 x 0.5 m patches 10 cm apart on z = 0, one larger floor-less piece.
  testing::AddRectangle({0, 0, 0}, {0.5f, 0, 0}, {0, 0.5f, 0}, 0.01f, 0.001f, rng, &p);
  testing::AddRectangle({0.6f, 0, 0}, {0.5f, 0, 0}, {0, 0.5f, 0}, 0.01f, 0.001f, rng, &p);
  auto d = DecomposePlanes(p, PlaneOptions{});
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->planes.size(), 1u);
  auto regions = GrowRegions(p, *d, RegionOptions{});
  ASSERT_TRUE(regions.ok());
  ASSERT_EQ(regions->size(), 2u);
  EXPECT_NEAR(static_cast<double>((*regions)[0].points.size()), p.size() / 2.0, p.size() * 0.02);
  // Mismatched decomposition -> INVALID_ARGUMENT.
  PlaneDecomposition wrong = *d;
  wrong.plane_of_point.pop_back();
  EXPECT_EQ(GrowRegions(p, wrong, RegionOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(GrowRegions, StoppersBehindTheGapSeparateTouchingFronts) {
  std::mt19937 rng(4);
  cloud::Points p;
  // Two fronts on y = 0 (normal towards -y, the room) touching at x = 0.5,
  // with a strip of carcass points 2 cm behind the joint.
  testing::AddRectangle({0, 0, 0}, {0.5f, 0, 0}, {0, 0, 0.6f}, 0.006f, 0.001f, rng, &p);
  testing::AddRectangle({0.505f, 0, 0}, {0.5f, 0, 0}, {0, 0, 0.6f}, 0.006f, 0.001f, rng, &p);
  for (float z = 0; z < 0.6f; z += 0.02f) p.emplace_back(0.502f, 0.02f, z);
  // Something in the room so the normal points to -y.
  testing::AddRectangle({0, -2, 0}, {1, 0, 0}, {0, 0, 0.3f}, 0.05f, 0, rng, &p);
  PlaneOptions po;
  po.min_plane_points = 200;
  auto d = DecomposePlanes(p, po);
  ASSERT_TRUE(d.ok());
  RegionOptions ro;
  auto with = GrowRegions(p, *d, ro);
  ro.stopper_depth = 0;  // Disabled.
  auto without = GrowRegions(p, *d, ro);
  ASSERT_TRUE(with.ok() && without.ok());
  auto fronts = [](const std::vector<Region>& rs) {
    int n = 0;
    for (const auto& r : rs) n += std::abs(r.normal.y()) > 0.9f && r.d < 0.05f && r.d > -0.05f;
    return n;
  };
  EXPECT_EQ(fronts(*without), 1);
  EXPECT_EQ(fronts(*with), 2);
}

// A gap seen only in patches (carcass points behind the joint over 0.36 m of
// the 0.6 m height with holes of 12 cm the 3 cm stoppers cannot close) leaks:
// the region is split along the line those points cover instead.
TEST(GrowRegions, SplitsAtAGapSeenOnlyInPatches) {
  std::mt19937 rng(5);
  cloud::Points p;
  testing::AddRectangle({0, 0, 0}, {0.5f, 0, 0}, {0, 0, 0.6f}, 0.006f, 0.001f, rng, &p);
  testing::AddRectangle({0.505f, 0, 0}, {0.5f, 0, 0}, {0, 0, 0.6f}, 0.006f, 0.001f, rng, &p);
  for (float z = 0; z < 0.6f; z += 0.01f) {
    if (std::fmod(z, 0.3f) < 0.18f) p.emplace_back(0.502f, 0.02f, z);
  }
  testing::AddRectangle({0, -2, 0}, {1, 0, 0}, {0, 0, 0.3f}, 0.05f, 0, rng, &p);
  PlaneOptions po;
  po.min_plane_points = 200;
  auto d = DecomposePlanes(p, po);
  ASSERT_TRUE(d.ok());
  auto fronts = [](const std::vector<Region>& rs) {
    std::vector<const Region*> out;
    for (const auto& r : rs) {
      if (std::abs(r.normal.y()) > 0.9f && r.d < 0.05f && r.d > -0.05f) out.push_back(&r);
    }
    return out;
  };
  RegionOptions ro;
  ro.split_coverage = 0;  // Disabled: the stoppers alone leak.
  auto unsplit = GrowRegions(p, *d, ro);
  ASSERT_TRUE(unsplit.ok());
  EXPECT_EQ(fronts(*unsplit).size(), 1u);
  auto split = GrowRegions(p, *d, RegionOptions{});
  ASSERT_TRUE(split.ok());
  const auto pieces = fronts(*split);
  ASSERT_EQ(pieces.size(), 2u);
  for (const Region* r : pieces) {
    float lo = 1e9f, hi = -1e9f;
    for (uint32_t i : r->points) {
      lo = std::min(lo, p[i].x());
      hi = std::max(hi, p[i].x());
    }
    // Each piece is one front: it ends at the joint (x = 0.502 +- 1 cm).
    EXPECT_TRUE(std::abs(hi - 0.502f) < 0.01f || std::abs(lo - 0.502f) < 0.01f) << lo << " " << hi;
    EXPECT_GT(hi - lo, 0.48f);
  }
  // A full coverage requirement leaves it whole.
  ro.split_coverage = 1;
  auto strict = GrowRegions(p, *d, ro);
  ASSERT_TRUE(strict.ok());
  EXPECT_EQ(fronts(*strict).size(), 1u);
}

}  // namespace
}  // namespace percept::kitchen
