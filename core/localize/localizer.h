// The whole pipeline of the cascade paper (Fig. 1) on one scan: render
// depth and reflectance images (IV-A), run each class's joint cascade
// (IV-E), ray-cast the points of each detection (V-A), match the class's
// point model by ICP from an initial pose taken from the detection (V-B)
// and score the match with D = mu + 3 sigma (V-C).
//
// Initial pose: the model stands upright at the centroid of the ray-cast
// points, moved back along the viewing ray by half the model's radius, at
// `yaw_starts` headings; an upright ICP (yaw and translation) from each;
// the `refined_starts` whose model explains the data best (paired share
// and rms of the data-to-model distances) are refined by a full 6-DoF ICP
// and the best refinement is the pose. ICP runs from the data to the model
// (every data point should lie on the model, whose hidden side has no
// data) and the pose is inverted. Detections of one object in overlapping views are merged (poses
// of one class closer than merge_distance: the one with the smaller D stays).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"
#include "core/localize/cascade.h"
#include "core/localize/detect.h"
#include "core/localize/icp.h"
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
};

// Fills `samples` (gas) and thins `points` to a voxel grid of `voxel`
// metres for ICP. INVALID_ARGUMENT when the cascades do not fit the class.
absl::Status Prepare(ClassModel* model, const NeuralGasOptions& gas, double voxel = 0.02);

struct LocalizeOptions {
  RenderOptions render;
  DetectOptions detect;
  IcpOptions coarse;  // Upright, from each start.
  IcpOptions fine;    // 6-DoF refinement of the best start.
  // The paper's: 250 samples, lambda 10 -> 0.01, eps 0.5 -> 0.005, t_max 10000.
  NeuralGasOptions gas;
  // Ray casting keeps the points from 10 cm before the object's front (the
  // 10th percentile of the ranges in the box) to this far behind it, metres.
  double depth_margin = 0.8;
  // Coarse results farther than this from their start (metres,
  // horizontally) slid off the detection and are dropped.
  double max_slide = 0.5;
  // Height of the floor in the world frame; points below floor + 3 cm are
  // not object points. NaN: unknown (keep all).
  double floor_height = std::numeric_limits<double>::quiet_NaN();
  int yaw_starts = 8;      // [1, 72].
  int refined_starts = 3;  // The best coarse results refined by the 6-DoF ICP, [1, yaw_starts].
  double merge_distance = 0.3;  // Metres.
  bool localize = true;         // false: detection only.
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
  int points = 0;            // Ray-cast data points.
  std::vector<int> indices;  // Their indices in the cloud.
};

struct LocalizeTimings {
  double render_ms = 0, detect_ms = 0, raycast_ms = 0, match_ms = 0, evaluate_ms = 0, total_ms = 0;
};

struct LocalizeResult {
  std::vector<RenderedView> views;
  std::vector<Localized> objects;
  LocalizeTimings timings;
};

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
