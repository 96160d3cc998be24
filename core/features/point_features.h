// Per-point geometric features: the node features of the pointwise model
// and of the AMN (amn paper, section 2: "simple geometric features").
//
// For each scale (a neighbourhood radius) the covariance of the neighbours
// gives eigenvalues l1 >= l2 >= l3 and the normal (eigenvector of l3); from
// them: linearity (l1-l2)/l1, planarity (l2-l3)/l1, scattering l3/l1,
// verticality 1-|n_z|, |n_z|, omnivariance, eigen-entropy, change of
// curvature, local density (neighbours per m^3, log). Per point also: height
// above the local ground (lowest point of its ground_cell x ground_cell
// column, robust percentile) and the vertical extent of its column.
// Points with too few neighbours at a scale get that scale's features from
// their k nearest neighbours instead, so no feature is NaN.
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

struct FeatureOptions {
  // Neighbourhood radii, metres; one block of covariance features per radius.
  std::vector<double> radii = {0.25, 0.5, 1.0};
  // Neighbours used per scale at most (nearest first); caps the cost in
  // dense regions.
  int max_neighbours = 48;
  // Side of the square ground columns, metres.
  double ground_cell = 2.0;

  absl::Status Validate() const;  // Names the first bad field.
};

void ToProto(const FeatureOptions& options, v1::PointFeatureParams* message);
absl::StatusOr<FeatureOptions> FromProto(const v1::PointFeatureParams& message);

int FeatureDim(const FeatureOptions& options);
std::vector<std::string> FeatureNames(const FeatureOptions& options);

// Features of `points` (all finite), one row per point, FeatureDim columns.
// Uses both cores; polls `cancel` and returns CANCELLED when it fires.
absl::StatusOr<Eigen::MatrixXf> ComputeFeatures(const cloud::Points& points,
                                                const FeatureOptions& options,
                                                const CancelToken& cancel = {});

}  // namespace percept::features
