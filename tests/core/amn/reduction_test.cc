#include "core/amn/reduction.h"

#include <map>
#include <random>

#include <gtest/gtest.h>

namespace percept::amn {
namespace {

// A 40 x 40 grid of ground (label 0) with a 4 x 4 patch of label 1 and
// one stray label-2 point inside the patch.
struct Scene {
  cloud::Points points;
  std::vector<int32_t> labels;
};

Scene Patch() {
  Scene scene;
  for (int x = 0; x < 40; ++x) {
    for (int y = 0; y < 40; ++y) {
      scene.points.emplace_back(0.1f * x, 0.1f * y, 0.0f);
      const bool patch = x >= 10 && x < 14 && y >= 20 && y < 24;
      scene.labels.push_back(x == 11 && y == 21 ? 2 : patch ? 1 : 0);
    }
  }
  return scene;
}

TEST(ReduceKdTree, PureSubtreesKeepLabelsPureAndMergeHomogeneousAreas) {
  const Scene scene = Patch();
  absl::StatusOr<Reduction> r =
      ReduceKdTree(scene.points, scene.labels, ReductionMode::kPureSubtrees);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->impure_points, 0u);
  ASSERT_EQ(r->group_of.size(), scene.points.size());
  std::vector<uint32_t> counted(r->size(), 0);
  std::vector<Eigen::Vector3d> sums(r->size(), Eigen::Vector3d::Zero());
  for (size_t i = 0; i < scene.points.size(); ++i) {
    const uint32_t g = r->group_of[i];
    ASSERT_LT(g, r->size());
    EXPECT_EQ(r->labels[g], scene.labels[i]) << "point " << i;
    ++counted[g];
    sums[g] += scene.points[i].cast<double>();
  }
  for (size_t g = 0; g < r->size(); ++g) {
    EXPECT_EQ(counted[g], r->count[g]);
    EXPECT_TRUE(r->points[g].isApprox((sums[g] / counted[g]).cast<float>(), 1e-5f));
  }
  // Every label survives, the stray point alone; 1600 points become few.
  EXPECT_EQ(r->labels[r->group_of[11 * 40 + 21]], 2);
  EXPECT_EQ(r->count[r->group_of[11 * 40 + 21]], 1u);
  EXPECT_LT(r->ratio(), 0.1);
  EXPECT_GT(r->size(), 3u);
}

TEST(ReduceKdTree, MaxGroupLimitsMergedSubtreesAndStaysPure) {
  const Scene scene = Patch();
  absl::StatusOr<Reduction> unlimited =
      ReduceKdTree(scene.points, scene.labels, ReductionMode::kPureSubtrees);
  absl::StatusOr<Reduction> limited =
      ReduceKdTree(scene.points, scene.labels, ReductionMode::kPureSubtrees, 12, 50);
  ASSERT_TRUE(unlimited.ok() && limited.ok());
  EXPECT_EQ(limited->impure_points, 0u);
  EXPECT_GT(limited->size(), unlimited->size());
  EXPECT_GE(limited->size(), scene.points.size() / 50);
  for (uint32_t count : limited->count) EXPECT_LE(count, 50u);
  for (size_t i = 0; i < scene.points.size(); ++i) {
    EXPECT_EQ(limited->labels[limited->group_of[i]], scene.labels[i]);
  }
}

TEST(ReduceKdTree, FixedDepthMergesBelowDmaxWithMajorityLabels) {
  const Scene scene = Patch();
  for (int d_max : {1, 3, 6}) {
    absl::StatusOr<Reduction> r =
        ReduceKdTree(scene.points, scene.labels, ReductionMode::kFixedDepth, d_max);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->size(), size_t{1} << d_max) << "d_max " << d_max;  // Balanced median splits.
    size_t impure = 0;
    for (size_t i = 0; i < scene.points.size(); ++i) {
      impure += r->labels[r->group_of[i]] != scene.labels[i];
    }
    EXPECT_EQ(impure, r->impure_points);
  }
  absl::StatusOr<Reduction> coarse =
      ReduceKdTree(scene.points, scene.labels, ReductionMode::kFixedDepth, 1);
  ASSERT_TRUE(coarse.ok());
  EXPECT_EQ(coarse->labels, (std::vector<int32_t>{0, 0}));
  EXPECT_EQ(coarse->impure_points, 16u);  // The patch is a minority in its half.
}

TEST(ReduceKdTree, NoneIsTheIdentity) {
  const Scene scene = Patch();
  absl::StatusOr<Reduction> r = ReduceKdTree(scene.points, scene.labels, ReductionMode::kNone);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->size(), scene.points.size());
  EXPECT_EQ(r->labels, scene.labels);
  EXPECT_DOUBLE_EQ(r->ratio(), 1.0);
}

TEST(ReduceKdTree, DuplicatePointsAndEmptyInput) {
  cloud::Points points(5, Eigen::Vector3f(1, 2, 3));
  absl::StatusOr<Reduction> r = ReduceKdTree(points, {0, 0, 1, 0, 0}, ReductionMode::kPureSubtrees);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->size(), 1u);  // Nothing to split: one group, majority label.
  EXPECT_EQ(r->labels[0], 0);
  EXPECT_EQ(r->impure_points, 1u);
  r = ReduceKdTree({}, {}, ReductionMode::kPureSubtrees);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->size(), 0u);
  EXPECT_DOUBLE_EQ(r->ratio(), 1.0);
}

TEST(ReduceKdTree, RejectsBadInput) {
  const Scene scene = Patch();
  EXPECT_EQ(ReduceKdTree(scene.points, {0, 1}, ReductionMode::kPureSubtrees).status().code(),
            absl::StatusCode::kInvalidArgument);
  absl::StatusOr<Reduction> r =
      ReduceKdTree(scene.points, scene.labels, ReductionMode::kFixedDepth, 0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("d_max"), std::string::npos);
}

TEST(ReduceVoxels, GroupsByCellAndAveragesRows) {
  const cloud::Points points = {
      {0.01f, 0.01f, 0}, {0.09f, 0.02f, 0}, {0.15f, 0.0f, 0}, {-0.05f, 0.0f, 0}};
  absl::StatusOr<Reduction> r = ReduceVoxels(points, 0.1);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->size(), 3u);
  EXPECT_EQ(r->group_of[0], r->group_of[1]);
  EXPECT_NE(r->group_of[0], r->group_of[2]);
  EXPECT_NE(r->group_of[0], r->group_of[3]);
  EXPECT_TRUE(r->labels.empty());
  Eigen::MatrixXf values(4, 2);
  values << 1, 10, 3, 20, 5, 30, 7, 40;
  const Eigen::MatrixXf means = GroupMeans(values, *r);
  EXPECT_FLOAT_EQ(means(r->group_of[0], 0), 2.0f);
  EXPECT_FLOAT_EQ(means(r->group_of[0], 1), 15.0f);
  EXPECT_FLOAT_EQ(means(r->group_of[2], 1), 30.0f);
  EXPECT_EQ(ReduceVoxels(points, 0).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::amn
