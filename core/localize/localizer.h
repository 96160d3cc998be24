// The whole pipeline of the cascade paper (Fig. 1) on one scan: render
// depth and reflectance images (IV-A), run each class's joint cascade
// (IV-E), ray-cast the points of each detection (V-A), match the class's
// point model by ICP from an initial pose taken from the detection (V-B)
// and score the match with D = mu + 3 sigma (V-C).
//
// The paper's steps and what this implementation adds, each an option
// (the paper gives no initial orientation and no rule for the points of
// a box behind or before the object):
// - Ray casting [paper]: the points drawn into the box, less the floor.
//   [added, layer_gap] the box's depth layers: the nearest layer spanning
//   the box is the object (occluders before it, the background behind it
//   are left out); layer_gap 0 takes the box's 10th-percentile range as the
//   object's front. [added, retry_layers] when that layer's best fit
//   scores worse than retry_score, the box's other layers are matched too
//   and the best score wins (validation scans 2001-2020, truth boxes: 23
//   of 131 had taken an occluder or the background; 80 -> 89 of 131
//   within 2 cm and 2 deg, 4 layers: 89, retry_score 0.01 or 0.012: 89).
// - Initial pose [paper: "from the detection"]: upright at the data's
//   centroid; [added, yaw_starts] at yaw_starts headings, [added,
//   start_at_visible] each moved so the model's side facing the laser lies
//   on the data; an upright ICP (yaw and translation) from each.
// - ICP [paper: closest points within a limit, Horn's closed form]: the
//   refined_starts best upright fits refined by a full 6-DoF ICP [paper]
//   or [added, default] an upright one, planar on a known floor (yaw and a
//   horizontal shift), with a shrinking limit on all the ray-cast points;
//   ICP runs from the data to the model (every data point should lie on
//   the model, whose hidden side has no data) and the pose is inverted.
// - Polish [added, polish_*]: the best fit turned by quarter turns and
//   shifted by a few cm, each refined by the fine ICP; the best score wins.
// - Choosing a fit [added]: mean data-to-model distance capped at the
//   ICP's limit, plus [free_space_weight] the share of the model's surface
//   the laser saw through (FreeSpaceCheck: a flipped chair whose seat
//   would stand before the laser scores worse than the right one).
// - D [paper]: the model's visible side and the data, both subsampled by
//   neural gas to the same count.
// - Verifying [added, verify_min_fitness, verify_max_free_space]: a
//   detection is kept only when its match is plausible: localized, at
//   least verify_min_fitness of the ray-cast data lies on the posed model,
//   and the laser saw through at most verify_max_free_space of it (a
//   cascade firing on a wall or another object leaves a poor fit). Both 0
//   and 1 (or localize false): every detection stays.
// Detections of one object in overlapping views are merged (poses of one
// class closer than merge_distance: the one with the smaller D stays).
// The paper's plain path: yaw_starts 1, refined_starts 1, polish_turns 0,
// polish_rounds 0, start_at_visible false, layer_gap 0, free_space_weight
// 0, fine.upright, fine.point_to_plane, coarse.keep_height and
// fine.keep_height false.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"
#include "core/localize/cascade.h"
#include "core/localize/detect.h"
#include "core/localize/icp.h"
#include "core/localize/icp_target.h"
#include "core/localize/match_quality.h"
#include "core/localize/neural_gas.h"
#include "core/localize/render.h"
#include "core/localize/samples.h"

namespace percept::localize {

// What the model database holds per class.
struct ClassModel {
  ObjectClass object;
  Cascade depth, reflectance;  // Same base window.
  // Point model in the object frame (metres, z up, origin on the floor at
  // the object's centre). May be empty: detection only.
  cloud::Points points;
  // Neural-gas samples of `points`, the paper's subsampled database model
  // (Fig. 7; computed by Prepare when empty).
  cloud::Points samples;
  // Filled by Prepare from `points` (LocalizeBox makes its own when empty):
  // the model's kd-tree for ICP, shared by every detection of the class,
  // and the 90th percentile of its points' distances from the z axis.
  std::shared_ptr<const IcpTarget> target;
  double radius = 0;
  cloud::Points normals;  // Per point (FreeSpaceCheck); empty: unweighted.
};

// The posed model (world <- object `pose`) against the range image of
// `view`: per model point the nearest range measured within `window`
// pixels of its pixel (the splats leave the sampling's gaps at silhouettes
// and thin parts; the nearest return around says what the laser surely
// passed); a point more than `margin` in front of it is `violating` (the
// laser saw through where the model claims a surface), one within
// `margin` of it `supported`; points behind are hidden (no evidence),
// points without a return around are not counted. Up to 2000 model points.
// With `normals` (one per model point) each point counts |cos| of its
// normal to the laser's ray (its share of the projected area: a surface
// seen edge-on, like a seat at the scanner's height, gets no return
// although it covers pixels); without, each counts 1.
struct FreeSpace {
  double supported = 0, violating = 0;
  // violating / (supported + violating), 0 when neither.
  double share() const {
    return supported + violating > 0 ? violating / (supported + violating) : 0;
  }
};
FreeSpace FreeSpaceCheck(const cloud::Points& model, const Eigen::Isometry3d& pose,
                         const RenderedView& view, double margin, int window = 2,
                         const cloud::Points& normals = {});

// Unit normals of a point model (PCA of the neighbours within `radius`,
// pcl::NormalEstimation); zero where undefined.
cloud::Points ModelNormals(const cloud::Points& points, double radius);

// 90th percentile of the points' horizontal distances from the origin.
double ModelRadius(const cloud::Points& points);

// Fills `samples` (gas) and thins `points` to a voxel grid of `voxel`
// metres for ICP. INVALID_ARGUMENT when the cascades do not fit the class.
absl::Status Prepare(ClassModel* model, const NeuralGasOptions& gas, double voxel = 0.02);

struct LocalizeOptions {
  RenderOptions render;
  DetectOptions detect;
  // Upright from each start, then the refinement of the best starts.
  // [added] The fine one is upright too (the objects stand on the floor),
  // and when floor_height is known both keep the start's height (yaw and a
  // horizontal shift only); the paper's 6-DoF refinement: fine.upright and
  // keep_height false. Planar cut the chairs' median translation error on
  // the truth boxes of validation scans 2001-2020 from 2.0 to 1.0 cm and
  // gave 80 of 131 poses within 2 cm and 2 deg (75 with 6 DoF; 76 with
  // an upright fine fit free in height). [added, default] The fine fit is
  // point to plane (fine.point_to_plane: the distances to the model's
  // tangent planes, not to its 1-2 cm voxel points, so thin parts like a
  // Volksbot's bars do not pull the pose to the voxel grid); with the
  // free-space change below, on the validation scans 2001-2060 (300-scan
  // cascades): truth boxes within 2 cm and 2 deg 291 -> 305 of 380 (chair
  // 121 -> 130 of 174, kurt 49 -> 50 of 59, volksbot 40 -> 43 of 56,
  // person 81 -> 82 of 91), matched detections 263 of 306 -> 273 of 305 (chair
  // 103 -> 107 of 131, kurt 45 -> 47 of 48, volksbot 40 -> 44 of 49);
  // point to plane alone (margin 0.05, weight 1): 299 and 267.
  IcpOptions coarse;
  IcpOptions fine;
  // The paper's: 250 samples, lambda 10 -> 0.01, eps 0.5 -> 0.005, t_max 10000.
  NeuralGasOptions gas;
  // Ray casting keeps the points from 10 cm before the object's front (the
  // 10th percentile of the ranges in the box) to this far behind it, metres.
  double depth_margin = 0.8;
  // Coarse results farther than this from their start (metres,
  // horizontally) slid off the detection and are dropped.
  double max_slide = 0.5;
  // Depth layers in the box (CastBox in localizer.cc): the nearest layer
  // spanning the box is the object; layers part at gaps of >= layer_gap
  // metres. 0: the box's 10th-percentile range is the object's front.
  double layer_gap = 0.15;
  // [added] When the chosen layer's best fit scores worse than retry_score
  // (metres, the fit score below), up to retry_layers of the box's other
  // layers (nearest first) are matched too and the best score wins: the
  // chosen layer may be an occluder or the background. 0 layers: off.
  int retry_layers = 2;  // [0, 16].
  double retry_score = 0.015;
  // Fits are also scored by the share of model points the laser saw
  // through (more than free_space_margin metres in front of the measured
  // range): weight relative to the ICP's final distance limit; 0: the
  // data-to-model distance alone. The margin (metres, > 0) is below a
  // chair's 3 cm backrest so that a fit sliding the model's back face onto
  // the data's front face (its front face then before the measured range)
  // is seen through; the weight is halved because thin parts the beams
  // passed beside (legs, bars) look seen through at the truth too.
  // Validation scans 2001-2060 with the point-to-plane fine fit, truth boxes
  // / matched detections within 2 cm and 2 deg: margin 0.05 weight 1: 299
  // / 267; 0.02 and 1: 298 / 273; 0.02 and 0.5: 305 / 273 (default); 0.02
  // and 0.25: 304 / 270; 0.03 and 0.5: 305 / 272.
  double free_space_weight = 0.5;
  double free_space_margin = 0.02;
  int free_space_window = 2;  // Pixels, [0, 8].
  // Height of the floor in the world frame; points below floor + 3 cm are
  // not object points. NaN: unknown (keep all).
  double floor_height = std::numeric_limits<double>::quiet_NaN();
  int yaw_starts = 8;  // [1, 72].
  // Each yaw start puts the centroid of the model's side facing the laser
  // on the data's centroid; false: the model's centre half its radius
  // behind the data's centroid, whatever the yaw.
  bool start_at_visible = true;
  // The upright fits from the yaw starts use at most this many of the
  // ray-cast points (evenly strided in range order); 0: all. The
  // refinement and the polish always use all. 300, chosen on the
  // validation scans 2001-2060 (300-scan cascades): truth-box poses within
  // 2 cm and 2 deg 292 of 380 (all points: 291; 200: 291), matched
  // detections within 262 of 304 (262, 262), 17 % less match time. (In
  // an earlier state, 200 lost the Kurt of a held-out scan in
  // server_cascade_kind_test; 300 keeps it.)
  int coarse_points = 300;
  // Pruning the upright fits: every yaw start runs coarse_prune_after
  // iterations, only the coarse_survivors best (scored as the fits below,
  // at the limit reached) run the remaining ones, resumed with that limit
  // (the fits one run would give); coarse_survivors >= yaw_starts (or
  // coarse_prune_after >= the coarse iterations): none pruned. 4 after 8
  // of 20 (30 % fewer upright iterations) was chosen on the validation
  // scans 2001-2020: 66 of 95 matched detections within 2 cm and 2 deg
  // (65 unpruned), 75 of 131 truth boxes (75); 4 after 6: 65 / 75, 3
  // after 6: 62 / 75, 4 after 4: 61 / 74.
  int coarse_survivors = 4;    // >= 1.
  int coarse_prune_after = 8;  // >= 1.
  int refined_starts = 3;      // The best coarse results refined by the 6-DoF ICP, [1, yaw_starts].
  // [added] Polish of the best refined fit: turned about its vertical axis
  // by k * 360 / (polish_turns + 1) degrees (k = 1..polish_turns, [0, 11];
  // 3: a quarter turn each way and a half turn), then shifted by
  // +-polish_shift metres along the object's x and y axes; each candidate
  // is refined by the fine ICP (polish_iterations iterations, [0, 10000],
  // 0: fine.iterations) and a better score takes over; the shifts repeat
  // from a better fit up to polish_rounds times ([0, 8]; 0 or
  // polish_shift 0: no shifts). Why: the yaw starts' upright fits miss
  // objects a quarter or half turn off whose true pose scores better, and
  // the fine ICP stops in local minima 2-3 cm off along a chair's backrest
  // axis (about its back's 3 cm thickness) where the truth's fit scores
  // better. Chosen on the validation scans
  // 2001-2060 (300-scan cascades, truth boxes within 2 cm and 2 degrees):
  // none 262 of 380 (chair 99/174, kurt 46/59, volksbot 38/56, person
  // 79/91); 3 turns + 0.03 m x 2 rounds x 20 iterations 291 (121, 49, 40,
  // 81), matched detections 229 -> 263 of 306; 0.04 m x 1 round 291 (259
  // detections); on 2001-2020 the turns alone gave 92 of 131, the shifts
  // alone 100, both 105 (89 without). Costs 7 to 11 fine ICPs per fit.
  int polish_turns = 3;
  double polish_shift = 0.03;  // Metres, >= 0.
  int polish_rounds = 2;
  int polish_iterations = 20;
  double verify_min_fitness = 0;     // [0, 1].
  double verify_max_free_space = 1;  // [0, 1].
  double merge_distance = 0.3;       // Metres.
  // [added] Detections of one class whose chosen layers share at least
  // this share of the smaller layer's points show one object (seen in two
  // overlapping views, or cut by one view's border): it is matched once,
  // from the detection with the most points, and the others take that
  // match (pose, D, fitness, free space, points; each keeps its view, box
  // and neighbours). 0: every detection matched on its own.
  double same_object_share = 0.5;  // [0, 1].
  bool localize = true;            // false: detection only.
  // Detections localized at once (ray casting, ICP, D), [1, 64]; the
  // results do not depend on it.
  int threads = 2;
  LocalizeOptions();
  absl::Status Validate() const;
};

struct Localized {
  int32_t label = 0;
  std::string name;
  int view = 0;  // Index of the rendered view.
  cv::Rect box;  // In that view, pixels.
  int neighbors = 0;
  bool localized = false;                                  // Pose, D and fitness are set.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // world <- object.
  double d = 0, mu = 0, sigma = 0;
  double fitness = 0, rms = 0;
  double free_space = 0;     // Share of model points the laser saw through at the pose.
  int points = 0;            // Ray-cast data points.
  std::vector<int> indices;  // Their indices in the cloud.
};

// Per stage: render and detect are wall times; ray cast, match and
// evaluate are summed over the detections (which run on
// LocalizeOptions::threads), total is the wall time of the whole call.
struct LocalizeTimings {
  double render_ms = 0, detect_ms = 0, raycast_ms = 0, match_ms = 0, evaluate_ms = 0, total_ms = 0;
};

struct LocalizeResult {
  std::vector<RenderedView> views;
  // `detections`: every view's detections that passed the verification;
  // `objects`: the same merged across views.
  std::vector<Localized> detections, objects;
  LocalizeTimings timings;
};

// The verification (LocalizeOptions::verify_*) of one localized detection.
bool Verified(const Localized& object, const LocalizeOptions& options);

// For each detection, the index of the detection whose match it takes
// (LocalizeOptions::same_object_share): itself, or one of its class with
// a larger chosen layer (`layers`: sorted point indices per detection)
// that holds at least `share` of the smaller layer's points. Detections
// are taken largest layer first, so a matched one always takes itself.
std::vector<size_t> MatchedWith(const std::vector<Localized>& detections,
                                const std::vector<std::vector<int>>& layers, double share);

// INVALID_ARGUMENT for bad options or clouds (also a cloud without a
// reflectance field: the reflectance cascades need one), FAILED_PRECONDITION
// for an empty model list, CANCELLED when cancelled.
absl::StatusOr<LocalizeResult> Localize(const std::vector<ClassModel>& models,
                                        const cloud::PointCloud& cloud,
                                        const LocalizeOptions& options,
                                        const CancelToken& cancel = {});

// The pose of one class's model in the points of one box (V-A..V-C),
// exposed for evaluation tools: fills pose, D, fitness of `object`.
absl::Status LocalizeBox(const ClassModel& model, const cloud::Points& points,
                         const RenderedView& view, const LocalizeOptions& options,
                         const CancelToken& cancel, Localized* object, LocalizeTimings* timings);

}  // namespace percept::localize
