// Simulated kitchen scans for the kitchen training, tests and evaluation
// (`percept eval kitchen`, percept_kitchen_eval): core/sim's kitchen family
// seen by the tilting laser from several poses whose clouds, already in the
// world frame, are concatenated - the paper's input is a registered set of
// scans (16 in its kitchen, section IV-A), resampled and "partially
// noiseless" (section III), so range noise is 3 mm. Several poses matter:
// the 4 mm gaps between coplanar 2 cm fronts are only seen through within
// about 11 degrees of their normal (ScanPlan).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"
#include "core/kitchen/semantic_map.h"
#include "core/sim/scenes.h"

namespace percept::kitchen {

struct KitchenScan {
  sim::Scene scene;
  cloud::PointCloud cloud;  // x y z reflectance label instance artifact, world frame.
};

struct ScanPose {
  Eigen::Isometry3d pose;
  double fov_deg, pitch_min_deg, pitch_max_deg, step_deg;
};

// The scan plan: a close sweep (30 degrees wide, fine steps) at every
// joint between units along the counter at knee height - the only views
// through the gaps - plus a wide low and a wide high scan.
std::vector<ScanPose> ScanPlan(const sim::Scene& scene, const sim::KitchenOptions& options,
                               double fine_step_deg, double wide_step_deg);

// fine_step_deg 0.14 and wide_step_deg 0.3 give about 1.1 M points for 6 units.
absl::StatusOr<KitchenScan> SimulateKitchen(uint64_t seed, double fine_step_deg = 0.14,
                                            double wide_step_deg = 0.3,
                                            const sim::KitchenOptions& options = {});

// The map class (MapClasses index) of a kitchen label id (core/sim/labels.h),
// as data/label_maps/sim_kitchen.txt groups them; -1 for none.
int32_t MapClassOf(int32_t label);

// A scan as training data (points and map classes).
absl::StatusOr<TrainingScan> ToTrainingScan(const KitchenScan& scan, std::string source);

}  // namespace percept::kitchen
