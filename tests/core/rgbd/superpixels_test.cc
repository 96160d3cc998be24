#include "core/rgbd/superpixels.h"

#include <set>

#include <gtest/gtest.h>

#include "core/rgbd/vocabulary.h"
#include "tests/core/rgbd/synthetic.h"

namespace percept::rgbd {
namespace {

using testing::SyntheticFrame;

// Regions containing pixels on both sides of the column boundary `x`.
int Straddling(const Superpixels& s, int x) {
  std::vector<int> side(s.count, 0);
  for (int v = 0; v < s.labels.rows; ++v) {
    for (int u = 0; u < s.labels.cols; ++u) side[s.labels.at<int>(v, u)] |= u < x ? 1 : 2;
  }
  int n = 0;
  for (int m : side) n += m == 3 ? 1 : 0;
  return n;
}

TEST(Superpixels, GridOfRegionsWithSymmetricAdjacency) {
  const Frame f = SyntheticFrame(
      150, 90, [](int, int) { return cv::Vec3b(120, 120, 120); }, [](int, int) { return 2.0f; });
  auto s = Oversegment(f, {});
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->count, 10 * 6);  // 150 x 90 pixels / S = 15.
  EXPECT_EQ(static_cast<int>(s->regions.size()), s->count);
  int pixels = 0;
  for (const auto& r : s->regions) {
    pixels += r.pixels;
    EXPECT_NEAR(r.depth, 2.0, 1e-4);
    EXPECT_NEAR(std::abs(r.normal.z()), 1.0, 1e-3);  // A fronto-parallel plane.
    EXPECT_LT(r.normal.z(), 0);                      // Towards the camera.
  }
  EXPECT_EQ(pixels, 150 * 90);
  // Grid adjacency: 4-neighbours plus touching diagonals are possible; each
  // region has 2 to 8 neighbours and every pair is listed once with i < j.
  std::vector<int> degree(s->count, 0);
  for (const auto& [i, j] : s->edges) {
    EXPECT_LT(i, j);
    ++degree[i];
    ++degree[j];
  }
  for (int d : degree) {
    EXPECT_GE(d, 2);
    EXPECT_LE(d, 8);
  }
  EXPECT_GE(s->edges.size(), static_cast<size_t>(9 * 6 + 10 * 5));
}

TEST(Superpixels, FollowColourAndDepthEdges) {
  // Colour edge at u = 52.
  const Frame colour = SyntheticFrame(
      150, 90, [](int u, int) { return u < 52 ? cv::Vec3b(30, 60, 200) : cv::Vec3b(200, 180, 40); },
      [](int, int) { return 2.0f; });
  auto a = Oversegment(colour, {});
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(Straddling(*a, 52), 0);
  // The same colour everywhere, a depth step of 0.5 m at u = 52: only the
  // depth channel of equation (1) separates the two sides.
  const Frame depth = SyntheticFrame(
      150, 90, [](int, int) { return cv::Vec3b(120, 120, 120); },
      [](int u, int) { return u < 52 ? 1.5f : 2.0f; });
  auto b = Oversegment(depth, {});
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(Straddling(*b, 52), 0);
  SlicOptions no_depth;
  no_depth.depth_scale = 0;
  auto c = Oversegment(depth, no_depth);
  ASSERT_TRUE(c.ok());
  EXPECT_GT(Straddling(*c, 52), 0);
  SlicOptions metric;
  metric.metric = true;
  auto d = Oversegment(depth, metric);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(Straddling(*d, 52), 0);
  // Section V's 3D search: a cluster contests only pixels within
  // search_radius in 3D, so none reaches across the 0.5 m step.
  SlicOptions search = metric;
  search.search_3d = true;
  auto e = Oversegment(depth, search);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(Straddling(*e, 52), 0);
  EXPECT_GT(e->count, 20);
  int pixels = 0;
  for (const auto& r : e->regions) pixels += r.pixels;
  EXPECT_EQ(pixels, 150 * 90);
  // OpenCV's SLIC (the reference) agrees on the colour edge.
  SlicOptions reference;
  reference.opencv = true;
  auto f = Oversegment(colour, reference);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(Straddling(*f, 52), 0);
  reference.search_3d = true;
  EXPECT_EQ(Oversegment(colour, reference).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Superpixels, RejectsHolesAndBadOptions) {
  const Frame holes = SyntheticFrame(
      60, 60, [](int, int) { return cv::Vec3b(1, 2, 3); },
      [](int u, int) { return u < 5 ? std::numeric_limits<float>::quiet_NaN() : 1.0f; });
  EXPECT_EQ(Oversegment(holes, {}).status().code(), absl::StatusCode::kInvalidArgument);
  SlicOptions bad;
  bad.region_size = 1;
  EXPECT_EQ(Oversegment(holes, bad).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Superpixels, Neighbours3dByDistance) {
  std::vector<Region> regions(4);
  regions[0].point = {0, 0, 1};
  regions[1].point = {0.1f, 0, 1};
  regions[2].point = {0.5f, 0, 1};
  regions[3].point = {0.05f, 0.05f, 1};
  const auto edges = RegionNeighbours3d(regions, 0.12);
  const std::vector<std::pair<int, int>> expected = {{0, 1}, {0, 3}, {1, 3}};
  EXPECT_EQ(edges, expected);
}

TEST(Vocabulary, Olvq1WordsSeparateTwoClasses) {
  cv::Mat x(400, 2, CV_32F);
  std::vector<int32_t> c(400);
  cv::RNG rng(3);
  for (int i = 0; i < 400; ++i) {
    c[i] = i % 2;
    x.at<float>(i, 0) = static_cast<float>(rng.gaussian(0.3) + (c[i] ? 1.0 : -1.0));
    x.at<float>(i, 1) = static_cast<float>(rng.gaussian(0.3));
  }
  VocabularyOptions o;
  o.words = 10;
  o.subsample = 0.5;
  auto v = TrainVocabulary(x, c, 2, o);
  ASSERT_TRUE(v.ok()) << v.status();
  EXPECT_EQ(v->words(), 10);
  // Words in proportion to the classes' shares of the random half: about 5 each.
  const auto ones = std::count(v->word_class.begin(), v->word_class.end(), 1);
  EXPECT_GE(ones, 4);
  EXPECT_LE(ones, 6);
  const auto words = Quantize(*v, x);
  int right = 0;
  for (int i = 0; i < 400; ++i) right += v->word_class[words[i]] == c[i] ? 1 : 0;
  EXPECT_GE(right, 390);
  EXPECT_TRUE(Quantize(*v, cv::Mat(3, 5, CV_32F)).empty());
  EXPECT_EQ(TrainVocabulary(x, {0, 1}, 2, o).status().code(), absl::StatusCode::kInvalidArgument);
  o.subsample = 0;
  EXPECT_EQ(TrainVocabulary(x, c, 2, o).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::rgbd
