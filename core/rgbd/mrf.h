// The non-associative MRF of the rgbd-mrf paper (sections III-B to III-D)
// over depth-aware superpixels: per region the appearance word w^A and the
// shape word w^S (features.h, vocabulary.h) and its position g; per edge of
// the region graph the discretized normal angle and the depth difference.
// The labeling minimizes equation (11),
//   E = l_color sum E^A + l_shape sum E^S + l_geom sum E^G + l_prior sum E^prior
//     + l_normals sum E^normals + l_depth sum E^depth,
// E^A = -log P(w^A | x) and E^S = -log P(w^S | x) (counts with Laplace
// smoothing), E^G = -log N(g; mu_x, Sigma_x) with g = (|u - W/2|, v) of
// the region centroid, E^prior = -log P(x), E^normals = -log P(x_i, x_j |
// phi-bar) over angle_bins bins of the angle between the region normals,
// and E^depth equation (9): 1 - e for equal labels, delta + e otherwise,
// e = exp(-dz^2 / (2 sigma^2)). Inference: the LP relaxation
// (lp_inference.h); its node marginals are the confidences phi_i, and a
// region whose best confidence is below unknown_below is `unknown` (-1).
//
// Section V's improvements, each an option (default off = the paper):
//   slic.metric       SLIC distances in metres (superpixels.h);
//   neighbours_3d     edges between regions whose 3D centres are within
//                     neighbour_radius, added to the image adjacency;
//   world_positions   g = (horizontal distance from the camera, height
//                     along `up`) in world metres instead of pixels;
//   height_edges      richer edge potentials: P(x_i, x_j | angle bin,
//                     vertical order of i and j: below / level / above);
//   baseline_cue      (ours, beyond the paper) the geometric baseline
//                     (geometric.h) run on the frame and its majority label
//                     in each region used as one more word: E^B = -log
//                     P(baseline label | x), Laplace-smoothed counts over
//                     {wall, ground, object, none}, weight lambda_baseline;
//                     the baseline's ground is the calibrated world z = 0
//                     plane, or estimated per frame when `up` is not z;
//   object_bias       (ours) nats taken off every region's object cost (with
//                     baseline_cue: of every region the baseline calls
//                     object): the operating point between object recall and
//                     precision (0 = the MAP labeling of equation (11));
//   refine_from_baseline (ours, needs baseline_cue) pixels the baseline calls
//                     object inside a region labelled ground that lie more
//                     than refine_ground_height above the baseline's ground
//                     plane, or inside a region labelled wall farther than
//                     refine_wall_distance from the plane of the region's
//                     baseline-wall pixels (at least 10 of them), become
//                     object: superpixels that straddle an object's foot or
//                     its silhouette against a wall. Such a pixel reports its
//                     region's phi(object) as confidence;
//   learn_weights     the six lambdas chosen by one pass of coordinate
//                     search over {0, 0.5, 1, 2} on a validation share of
//                     the training frames (pixel accuracy), then the tables
//                     retrained on all frames.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/rgbd/features.h"
#include "core/rgbd/frame.h"
#include "core/rgbd/hole_filling.h"
#include "core/rgbd/lp_inference.h"
#include "core/rgbd/superpixels.h"
#include "core/rgbd/vocabulary.h"

namespace percept::rgbd {

struct MrfWeights {
  double color = 1, shape = 1, geom = 1, prior = 1;  // The paper: all 1.0.
  double normals = 0.2, depth = 0.2;  // Regularization; the paper's 0, 0.2 (default), 1.0.
  double baseline = 1;                // E^B, with baseline_cue only.
};

struct MrfOptions {
  HoleFillingOptions holes;
  SlicOptions slic;
  FeatureOptions features;
  VocabularyOptions vocabulary;  // 200 words, 30 % subsample.
  MrfWeights weights;
  double depth_delta = 0.8;    // delta of equation (9).
  double depth_sigma = 0.05;   // sigma of equation (9), metres.
  int angle_bins = 6;          // K.
  double laplace = 1;          // Laplace smoothing count.
  double unknown_below = 0.5;  // Confidence under which a region is unknown; 0: never.
  // Section V.
  bool neighbours_3d = false;
  double neighbour_radius = 0.12;  // Metres.
  bool world_positions = false;
  Eigen::Vector3d up{0, 0, 1};  // World up (core/sim: z); tabletop camera frames: (0, -1, 0).
  bool height_edges = false;
  double level_height = 0.05;  // Metres: closer heights are "level".
  bool baseline_cue = false;
  double object_bias = 0;  // Nats.
  bool refine_from_baseline = false;
  double refine_ground_height = 0.02;  // Metres; chosen on the validation rooms.
  double refine_wall_distance = 0.10;  // Metres; chosen on the validation rooms.
  bool learn_weights = false;
  double validation_share = 0.25;
  absl::Status Validate() const;
};

struct MrfModel {
  MrfOptions options;  // As trained; weights possibly learned.
  Vocabulary appearance, shape;
  std::vector<double> appearance_cost;         // classes x words: -log P(w^A | l).
  std::vector<double> shape_cost;              // classes x words: -log P(w^S | l).
  std::vector<Eigen::Vector2d> position_mean;  // Per class.
  std::vector<Eigen::Matrix2d> position_cov;
  std::vector<double> prior_cost;  // Per class: -log P(l).
  // baseline_cue: classes x kBaselineWords, -log P(baseline label | l); else empty.
  std::vector<double> baseline_cost;
  int edge_bins = 0;
  std::vector<double> pair_cost;  // edge_bins x classes x classes: -log P(l, l' | bin).
  int regions_trained = 0;
};

// Baseline labels as words: wall, ground, object, none (no depth).
constexpr int kBaselineWords = kNumClasses + 1;

struct StageSeconds {
  double holes = 0, slic = 0, features = 0, words = 0, energy = 0, inference = 0;
  double baseline = 0;  // baseline_cue: the geometric baseline, beside holes..features.
  double Total() const { return holes + slic + features + words + energy + inference; }
};

struct MrfLabeling {
  std::vector<int32_t> labels;    // Per pixel: class index, -1 unknown.
  std::vector<float> confidence;  // Per pixel: phi of the region's best class.
  std::vector<int32_t> segments;  // Per pixel: superpixel index.
  int regions = 0;
  std::vector<std::array<double, kNumClasses>> region_confidence;  // phi_i, sums to 1.
  bool integral = false;  // LP solution integral (relaxation tight).
  int lp_nodes = 0;       // Regions left to Clp after dead-end elimination.
  double lower_bound = 0, energy = 0;
  StageSeconds seconds;
};

// Learns vocabularies and tables from frames with pixel truth (-1 ignored).
// INVALID_ARGUMENT for bad options, a frame without depth or a truth vector
// of the wrong size (naming the frame), or no labeled region at all. A class
// without training regions keeps Laplace-smoothed tables and the pooled
// position Gaussian.
absl::StatusOr<MrfModel> TrainMrf(const std::vector<LabeledFrame>& frames,
                                  const MrfOptions& options, const JobContext& job = {});

// Labels one frame. `weights` overrides the model's (e.g. for the paper's
// regularization sweep) when given.
absl::StatusOr<MrfLabeling> LabelMrf(const MrfModel& model, const Frame& frame,
                                     const CancelToken& cancel = {},
                                     const MrfWeights* weights = nullptr);

// One frame labeled under several weight settings, the superpixels and
// features computed once (the paper's regularization sweep).
absl::StatusOr<std::vector<MrfLabeling>> LabelMrfSweep(const MrfModel& model, const Frame& frame,
                                                       const std::vector<MrfWeights>& weights,
                                                       const CancelToken& cancel = {});

// Consistency of a model read from storage (sizes, finite costs).
absl::Status ValidateModel(const MrfModel& model);

}  // namespace percept::rgbd
