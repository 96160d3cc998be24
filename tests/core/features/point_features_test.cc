#include "core/features/point_features.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

namespace percept::features {
namespace {

using ::testing::HasSubstr;

// Column `name` ("linearity@0.5", "height_above_ground") of `f`.
Eigen::VectorXf Column(const Eigen::MatrixXf& f, const FeatureOptions& options,
                       const std::string& name) {
  const std::vector<std::string> names = FeatureNames(options);
  const auto it = std::find(names.begin(), names.end(), name);
  EXPECT_NE(it, names.end()) << name;
  if (it == names.end()) return {};
  return f.col(it - names.begin());
}

// Grid of side `size` metres with `step` spacing in the plane spanned by u, v.
cloud::Points Grid(const Eigen::Vector3f& u, const Eigen::Vector3f& v, float size, float step,
                   const Eigen::Vector3f& origin = Eigen::Vector3f::Zero()) {
  cloud::Points points;
  for (float a = 0; a <= size; a += step) {
    for (float b = 0; b <= size; b += step) points.push_back(origin + a * u + b * v);
  }
  return points;
}

// `count` uniformly random points in the square [0, size]^2 of the plane u, v.
cloud::Points RandomPlane(const Eigen::Vector3f& u, const Eigen::Vector3f& v, float size,
                          int count) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> coordinate(0, size);
  cloud::Points points;
  for (int i = 0; i < count; ++i) points.push_back(coordinate(rng) * u + coordinate(rng) * v);
  return points;
}

cloud::Points Line(const Eigen::Vector3f& direction, float length, float step) {
  cloud::Points points;
  for (float t = 0; t <= length; t += step) points.push_back(t * direction);
  return points;
}

// Rows of points at least `margin` from the grid's border (edge effects).
std::vector<int> Interior(const cloud::Points& points, float lo, float hi) {
  std::vector<int> rows;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    if (p.x() >= lo && p.x() <= hi && p.y() >= lo && p.y() <= hi) rows.push_back(i);
  }
  return rows;
}

TEST(PointFeaturesTest, HorizontalPlaneIsPlanarAndNotVertical) {
  const FeatureOptions options;
  // A lattice commensurate with every scale's voxels: ideal neighbourhoods.
  const cloud::Points points =
      Grid(Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(), 8, 1 / 32.f);
  const auto f = ComputeFeatures(points, options);
  ASSERT_TRUE(f.ok()) << f.status();
  ASSERT_EQ(f->rows(), static_cast<Eigen::Index>(points.size()));
  ASSERT_EQ(f->cols(), FeatureDim(options));
  EXPECT_TRUE(f->allFinite());
  for (double r : options.radii) {
    const Eigen::VectorXf planarity = Column(*f, options, absl::StrCat("planarity@", r));
    const Eigen::VectorXf verticality = Column(*f, options, absl::StrCat("verticality@", r));
    const Eigen::VectorXf linearity = Column(*f, options, absl::StrCat("linearity@", r));
    const Eigen::VectorXf scattering = Column(*f, options, absl::StrCat("scattering@", r));
    for (int i : Interior(points, 2.5, 5.5)) {
      EXPECT_GT(planarity[i], 0.9) << "r " << r;
      EXPECT_LT(linearity[i], 0.1) << "r " << r;
      EXPECT_LT(scattering[i], 1e-4) << "r " << r;
      EXPECT_LT(verticality[i], 1e-4) << "r " << r;
    }
  }
  const Eigen::VectorXf height = Column(*f, options, "height_above_ground");
  EXPECT_LT(height.cwiseAbs().maxCoeff(), 1e-5);
}

TEST(PointFeaturesTest, RandomlySampledPlaneIsPlanarOnAverage) {
  const FeatureOptions options;
  const cloud::Points points =
      RandomPlane(Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(), 8, 40000);
  const auto f = ComputeFeatures(points, options);
  ASSERT_TRUE(f.ok()) << f.status();
  const std::vector<int> interior = Interior(points, 2.5, 5.5);
  for (double r : options.radii) {
    const Eigen::VectorXf planarity = Column(*f, options, absl::StrCat("planarity@", r));
    const Eigen::VectorXf verticality = Column(*f, options, absl::StrCat("verticality@", r));
    // About 50 support centroids per neighbourhood: sampling noise of the
    // covariance makes single values scatter, the mean stays near 1.
    EXPECT_GT(planarity(interior).mean(), r < 0.5 ? 0.8 : 0.9) << "r " << r;
    EXPECT_LT(verticality(interior).maxCoeff(), 1e-3) << "r " << r;
  }
}

TEST(PointFeaturesTest, VerticalPlaneIsVertical) {
  const FeatureOptions options;
  const cloud::Points points =
      Grid(Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitZ(), 8, 1 / 32.f);
  const auto f = ComputeFeatures(points, options);
  ASSERT_TRUE(f.ok()) << f.status();
  const Eigen::VectorXf verticality = Column(*f, options, "verticality@0.5");
  const Eigen::VectorXf planarity = Column(*f, options, "planarity@0.5");
  const Eigen::VectorXf height = Column(*f, options, "height_above_ground");
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].x() < 2 || points[i].x() > 6 || points[i].z() < 2 || points[i].z() > 6) continue;
    EXPECT_GT(verticality[i], 0.99);
    EXPECT_GT(planarity[i], 0.9);
    EXPECT_NEAR(std::expm1(height[i]), points[i].z(), 0.25);  // floor: 2nd percentile
  }
}

TEST(PointFeaturesTest, LineIsLinearWithItsDirection) {
  const FeatureOptions options;
  for (const auto& [direction, vertical] :
       {std::pair{Eigen::Vector3f(1, 0, 0), 0.0f}, std::pair{Eigen::Vector3f(0, 0, 1), 1.0f}}) {
    const cloud::Points points = Line(direction, 10, 0.02f);
    const auto f = ComputeFeatures(points, options);
    ASSERT_TRUE(f.ok()) << f.status();
    for (double r : options.radii) {
      const Eigen::VectorXf linearity = Column(*f, options, "linearity@" + absl::StrCat(r));
      const Eigen::VectorXf direction_z = Column(*f, options, "direction_z@" + absl::StrCat(r));
      for (size_t i = 0; i < points.size(); ++i) {
        const float t = points[i].norm();
        if (t < 3 || t > 7) continue;
        EXPECT_GT(linearity[i], 0.99) << "r " << r;
        EXPECT_NEAR(direction_z[i], vertical, 0.01) << "r " << r;
      }
    }
  }
}

TEST(PointFeaturesTest, HeightAboveGroundAndColumnExtent) {
  FeatureOptions options;
  cloud::Points points = Grid(Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(), 6, 0.1f);
  points.push_back({3.05f, 3.05f, 4.0f});  // e.g. a wire above the road
  const auto f = ComputeFeatures(points, options);
  ASSERT_TRUE(f.ok()) << f.status();
  const int wire = static_cast<int>(points.size()) - 1;
  EXPECT_NEAR(Column(*f, options, "height_above_ground")[wire], std::log1p(4.0), 1e-5);
  EXPECT_NEAR(Column(*f, options, "column_extent")[wire], std::log1p(4.0), 1e-5);
  EXPECT_NEAR(Column(*f, options, "below_column_top")[wire], 0.0, 1e-5);
  EXPECT_NEAR(Column(*f, options, "below_column_top")[0], 0.0, 1e-5);  // its own column is flat
}

TEST(PointFeaturesTest, DegenerateInputsGiveFiniteFeatures) {
  const FeatureOptions options;
  const std::vector<cloud::Points> inputs = {
      {{1, 2, 3}},
      {{1, 2, 3}, {1.1f, 2, 3}},
      cloud::Points(200, Eigen::Vector3f(5, 5, 5)),
      {{0, 0, 0}, {100, 0, 0}, {0, 100, 0}},
      {{-3e38f, 0, -3e38f}, {3e38f, 3e38f, 3e38f}, {0, 0, 0}, {1e-30f, 0, 0}},
      Line(Eigen::Vector3f(1, 1, 0).normalized(), 0.1f, 0.05f),
  };
  for (const cloud::Points& points : inputs) {
    const auto f = ComputeFeatures(points, options);
    ASSERT_TRUE(f.ok()) << f.status();
    EXPECT_EQ(f->rows(), static_cast<Eigen::Index>(points.size()));
    EXPECT_TRUE(f->allFinite()) << points.size() << " points";
  }
  // Duplicates read as isotropic: no shape at all.
  const auto f = ComputeFeatures(inputs[2], options);
  ASSERT_TRUE(f.ok());
  EXPECT_FLOAT_EQ(Column(*f, options, "scattering@0.25")[0], 1.0f);
  EXPECT_FLOAT_EQ(Column(*f, options, "linearity@0.25")[0], 0.0f);
  // Two points: a line.
  const auto two = ComputeFeatures(inputs[1], options);
  ASSERT_TRUE(two.ok());
  EXPECT_NEAR(Column(*two, options, "linearity@0.25")[0], 1.0f, 1e-6);
}

TEST(PointFeaturesTest, EmptyInputGivesNoRows) {
  const auto f = ComputeFeatures({}, FeatureOptions{});
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->rows(), 0);
  EXPECT_EQ(f->cols(), FeatureDim(FeatureOptions{}));
}

TEST(PointFeaturesTest, NonFinitePointIsRejected) {
  const cloud::Points points = {{0, 0, 0}, {NAN, 0, 0}};
  const auto f = ComputeFeatures(points, FeatureOptions{});
  EXPECT_EQ(f.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(f.status().message(), HasSubstr("points[1]"));
}

TEST(PointFeaturesTest, CancelledTokenReturnsCancelled) {
  CancelToken cancel;
  cancel.Cancel();
  const cloud::Points points = Grid(Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(), 4, 0.05f);
  EXPECT_EQ(ComputeFeatures(points, FeatureOptions{}, cancel).status().code(),
            absl::StatusCode::kCancelled);
}

TEST(PointFeaturesTest, IsDeterministic) {
  const FeatureOptions options;
  cloud::Points points = Grid(Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitZ(), 5, 0.07f);
  const auto first = ComputeFeatures(points, options);
  const auto second = ComputeFeatures(points, options);
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_EQ(*first, *second);
}

TEST(FeatureOptionsTest, ValidateNamesTheField) {
  FeatureOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.radii = {};
  EXPECT_THAT(options.Validate().message(), HasSubstr("radii"));
  options.radii = {0.5, 0.0};
  EXPECT_THAT(options.Validate().message(), HasSubstr("radii[1]"));
  options = {};
  options.max_neighbours = 2;
  EXPECT_THAT(options.Validate().message(), HasSubstr("max_neighbours"));
  options = {};
  options.ground_cell = NAN;
  EXPECT_THAT(options.Validate().message(), HasSubstr("ground_cell"));
  EXPECT_EQ(ComputeFeatures({{0, 0, 0}}, options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(FeatureOptionsTest, ProtoRoundTripAndVersionCheck) {
  FeatureOptions options;
  options.radii = {0.3, 1.5};
  options.max_neighbours = 20;
  options.ground_cell = 3;
  v1::PointFeatureParams message;
  ToProto(options, &message);
  EXPECT_EQ(message.version(), static_cast<uint32_t>(kFeatureVersion));
  const auto back = FromProto(message);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->radii, options.radii);
  EXPECT_EQ(back->max_neighbours, 20);
  EXPECT_EQ(back->ground_cell, 3);

  message.set_version(kFeatureVersion + 1);
  EXPECT_THAT(FromProto(message).status().message(), HasSubstr("version"));
  ToProto(options, &message);
  message.set_max_neighbours(0);
  EXPECT_THAT(FromProto(message).status().message(), HasSubstr("max_neighbours"));
}

TEST(FeatureOptionsTest, NamesMatchDimension) {
  FeatureOptions options;
  EXPECT_EQ(static_cast<int>(FeatureNames(options).size()), FeatureDim(options));
  EXPECT_EQ(FeatureDim(options),
            static_cast<int>(options.radii.size()) * kFeaturesPerScale + kGlobalFeatures);
}

}  // namespace
}  // namespace percept::features
