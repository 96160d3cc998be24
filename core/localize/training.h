// Training the localizer's model database from labeled scans (cascade
// paper, sections IV-C and IV-D, and the object models of section V):
// every scan is rendered (render.h), the valid truth boxes of each class
// (samples.h) are its positive patches in the depth and in the
// reflectance image (and their mirror images), the views with the class's
// instances (grown by half) left out are its negative images, and one
// depth and one reflectance cascade per class are trained (TrainCascade).
// A class's point model is the union of its instances' points in their
// object frames, voxel-averaged; it needs the objects' poses (`objects`,
// known for simulated scans), so scans without poses add training images
// only and a class whose instances never come with a pose is detection-only.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"
#include "core/localize/cascade.h"
#include "core/localize/localizer.h"
#include "core/localize/samples.h"

namespace percept::localize {

struct TrainingScan {
  // x y z, reflectance (or intensity), sensor_origin = the laser's pose.
  cloud::PointCloud cloud;
  std::vector<int32_t> labels;     // Per point: an ObjectClass::label, or anything else.
  std::vector<int32_t> instances;  // Per point: object instance id, <= 0 none.
  // Objects with known pose and 3D box (may be empty): point models, and
  // truth boxes of occluded or cut objects are not used as positives.
  std::vector<ObjectBox> objects;
  // Surface models of posed objects (instance -> points in its object
  // frame, e.g. sim::SampleObjectSurface): a class with one takes the
  // first such instance's surface as its point model instead of the
  // instances' scan points (the model database of known objects).
  std::map<int32_t, cloud::Points> surfaces;
  std::string source;  // For messages.
};

struct LocalizerTrainOptions {
  // Per-class cascades; width, height and seed are set per class and
  // modality (seed + 2 class + modality).
  TrainOptions cascade;
  RenderOptions render;
  bool mirror = true;          // Mirror images of the positives as well.
  double model_voxel = 0.015;  // Point model voxel, metres, > 0.
  NeuralGasOptions gas;        // The database model's samples (paper: 250).
  LocalizerTrainOptions();     // cascade: 18 stages, 3000 features per stage.
  absl::Status Validate() const;
};

struct ClassTrainReport {
  std::string name;
  int positives = 0;     // Patches per modality (with mirror images).
  int model_points = 0;  // Voxel-averaged point model.
  TrainReport depth, reflectance;
};

// Classes with no valid positive are INVALID_ARGUMENT (naming the class);
// bad scans (sizes, missing fields, no reflectance) INVALID_ARGUMENT naming
// the scan; CANCELLED when cancelled. Progress: "features" while rendering,
// "optimizing" per cascade stage.
absl::StatusOr<std::vector<ClassModel>> TrainLocalizer(
    const std::vector<TrainingScan>& scans, const std::vector<ObjectClass>& classes,
    const LocalizerTrainOptions& options, const JobContext& job,
    std::vector<ClassTrainReport>* report = nullptr);

}  // namespace percept::localize
