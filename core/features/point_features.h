// Per-point geometric features: the node features of the pointwise model
// and of the AMN (amn paper, section 2: "simple geometric features").
//
// Multi-scale local covariance features. For each scale (a neighbourhood
// radius r) the cloud is reduced to the centroids of a voxel grid with leaf
// r / 4 (the "support"), and one radius-r query per support voxel, around the
// voxel's centroid, over the support of that scale, gives the covariance of
// at most max_neighbours support centroids (nearest first). Every point of a
// voxel shares its voxel's shape features. Voxel supports make the
// neighbourhood independent of the scanner's varying point density and keep
// the cost of a scale proportional to its voxel count: coarse scales are
// cheap, so the total is close to that of the finest scale alone.
//
// From the eigenvalues l1 >= l2 >= l3 of the covariance (e_i = l_i / sum l),
// the normal n (eigenvector of l3) and the principal direction d (of l1),
// each scale contributes kFeaturesPerScale values, in this order:
//   linearity (l1-l2)/l1, planarity (l2-l3)/l1, scattering l3/l1,
//   verticality 1-|n_z|, |d_z| (vertical lines: poles; horizontal: wires),
//   omnivariance (e1 e2 e3)^(1/3), eigen-entropy -sum e_i ln e_i,
//   change of curvature e3, spread sqrt(l1) / r,
//   log density log(1 + points in the neighbourhood / (4/3 pi r^3)),
//   vertical offset (z - neighbourhood mean z) / r of the point itself.
// Then per point (kGlobalFeatures): height above the local ground, height
// of the point's column top above the ground (column extent), and depth
// below the column top, each as log(1 + metres) (negative heights read as
// 0): the log tempers a linear model's extrapolation in height, e.g. calling
// a 20 m facade a wire because wires hang higher than the low facades it
// was trained on. The ground of a point is the lowest robust
// floor (2nd percentile of z) among its ground_cell x ground_cell column and
// the 8 around it; the column top is the highest z of its own column.
//
// Degenerate neighbourhoods get defined values: a voxel with fewer than 3
// support centroids within r takes its 8 nearest centroids at any distance;
// a zero covariance (one distinct position) reads as isotropic (e_i = 1/3,
// linearity = planarity = 0, scattering = 1, normal +z). No output is NaN.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"
#include "percept/v1/model.pb.h"

namespace percept::features {

inline constexpr int kFeaturesPerScale = 11;
inline constexpr int kGlobalFeatures = 3;
// Layout version written to PointFeatureParams.version; FromProto accepts
// only this one, so a model never runs on features it was not trained on.
inline constexpr int kFeatureVersion = 1;

struct FeatureOptions {
  // Neighbourhood radii, metres, each in [0.05, 20]; one block of features
  // per radius. The defaults span a pole's or a wire's cross-section
  // (0.25 m) to a tree crown or a facade bay (2 m) on Oakland-like
  // vehicle-borne laser scans (point spacing 2 to 20 cm).
  std::vector<double> radii = {0.25, 0.5, 1.0, 2.0};
  // Support centroids used per query at most (nearest first), in [3, 1000];
  // a plane at leaf r/4 has about 50 centroids within r.
  int max_neighbours = 48;
  // Side of the square ground columns, metres, in [0.1, 100].
  double ground_cell = 2.0;

  absl::Status Validate() const;  // Names the first bad field.
};

void ToProto(const FeatureOptions& options, v1::PointFeatureParams* message);
// Validates the options and the layout version.
absl::StatusOr<FeatureOptions> FromProto(const v1::PointFeatureParams& message);

int FeatureDim(const FeatureOptions& options);
// One name per column, e.g. "linearity@0.25", "height_above_ground".
std::vector<std::string> FeatureNames(const FeatureOptions& options);

// Features of `points` (all finite), one row per point, FeatureDim columns.
// O(sum over scales of voxels x max_neighbours x log voxels); about 0.4 s of
// CPU for 100 k Oakland points with the defaults (0.2 s on two idle cores). Uses every hardware
// thread, polls `cancel` and returns CANCELLED when it fires; INVALID_ARGUMENT for bad options or a
// non-finite point.
absl::StatusOr<Eigen::MatrixXf> ComputeFeatures(const cloud::Points& points,
                                                const FeatureOptions& options,
                                                const CancelToken& cancel = {});

}  // namespace percept::features
