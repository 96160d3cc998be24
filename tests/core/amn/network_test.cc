#include "core/amn/network.h"

#include <set>

#include <gtest/gtest.h>

namespace percept::amn {
namespace {

cloud::Points Line(int n, float step) {
  cloud::Points points;
  for (int i = 0; i < n; ++i) points.emplace_back(step * static_cast<float>(i), 0.0f, 0.0f);
  return points;
}

TEST(BuildGraph, SymmetricKnnEdgesAppearOnce) {
  // Points on a line: each point's 2 nearest are its neighbours on either
  // side (ends: the next two), so the symmetric graph is the chain plus
  // the two end skips.
  const cloud::Points points = Line(10, 0.5f);
  GraphOptions options;
  options.neighbours = 2;
  absl::StatusOr<Neighbourhood> graph = BuildGraph(points, options);
  ASSERT_TRUE(graph.ok()) << graph.status();
  std::set<std::pair<uint32_t, uint32_t>> edges(graph->edges.begin(), graph->edges.end());
  EXPECT_EQ(edges.size(), graph->edges.size());
  for (uint32_t i = 0; i + 1 < 10; ++i) EXPECT_TRUE(edges.count({i, i + 1})) << i;
  EXPECT_TRUE(edges.count({0, 2}));
  EXPECT_TRUE(edges.count({7, 9}));
  EXPECT_EQ(edges.size(), 11u);
  for (size_t e = 0; e < graph->edges.size(); ++e) {
    const auto [i, j] = graph->edges[e];
    EXPECT_LT(i, j);
    EXPECT_NEAR(graph->length[e], 0.5f * static_cast<float>(j - i), 1e-6f);
  }
  EXPECT_NEAR(graph->spacing[5], 0.5f, 1e-6f);
  EXPECT_NEAR(graph->spacing[0], 0.75f, 1e-6f);
}

TEST(BuildGraph, RadiusDropsLongEdges) {
  cloud::Points points = Line(5, 0.1f);
  points.emplace_back(10.0f, 0.0f, 0.0f);  // Far away.
  GraphOptions options;
  options.neighbours = 3;
  options.radius = 0.25;
  absl::StatusOr<Neighbourhood> graph = BuildGraph(points, options);
  ASSERT_TRUE(graph.ok());
  for (size_t e = 0; e < graph->edges.size(); ++e) {
    EXPECT_LE(graph->length[e], 0.25f);
    EXPECT_NE(graph->edges[e].second, 5u);
  }
  EXPECT_FALSE(graph->edges.empty());
}

TEST(BuildGraph, FewerPointsThanNeighboursAndTinyClouds) {
  GraphOptions options;
  options.neighbours = 8;
  absl::StatusOr<Neighbourhood> graph = BuildGraph(Line(3, 1.0f), options);
  ASSERT_TRUE(graph.ok());
  EXPECT_EQ(graph->edges.size(), 3u);  // A triangle.
  graph = BuildGraph(Line(1, 1.0f), options);
  ASSERT_TRUE(graph.ok());
  EXPECT_TRUE(graph->edges.empty());
  EXPECT_EQ(graph->spacing.size(), 1u);
}

TEST(BuildGraph, RejectsBadOptions) {
  GraphOptions options;
  options.neighbours = 0;
  absl::StatusOr<Neighbourhood> graph = BuildGraph(Line(4, 1.0f), options);
  ASSERT_EQ(graph.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(graph.status().message().find("neighbours"), std::string::npos);
  options.neighbours = 4;
  options.radius = -1;
  EXPECT_EQ(BuildGraph(Line(4, 1.0f), options).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::amn
