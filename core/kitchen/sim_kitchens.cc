#include "core/kitchen/sim_kitchens.h"

#include <cmath>

#include "core/sim/labels.h"
#include "core/sim/laser.h"
#include "core/sim/ray_caster.h"

namespace percept::kitchen {
namespace {

Eigen::Isometry3d FacingPlusY(const Eigen::Vector3d& eye) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = eye;
  pose.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

}  // namespace

// The scan plan: a close sweep (30 degrees wide, fine steps) at every
// joint between units along the counter at knee height - the only views
// through the gaps - plus a wide low and a wide high scan.
std::vector<ScanPose> ScanPlan(const sim::Scene& scene, const sim::KitchenOptions& options,
                               double fine_step_deg, double wide_step_deg) {
  const Eigen::Vector3d eye = scene.laser_pose.translation();
  const double row = (options.units + 1) * 0.6;
  std::vector<ScanPose> plan;
  for (int k = 0; k <= options.units + 1; ++k) {
    plan.push_back({FacingPlusY({-row / 2 + 0.6 * k, eye.y(), 0.55}), 30, -20, 45, fine_step_deg});
  }
  plan.push_back({FacingPlusY({eye.x(), eye.y(), 0.55}), 180, -30, 50, wide_step_deg});
  plan.push_back({scene.laser_pose, 180, -40, 40, wide_step_deg});
  return plan;
}

// fine_step_deg 0.14 and wide_step_deg 0.3 give about 1.1 M points for 6 units.
absl::StatusOr<KitchenScan> SimulateKitchen(uint64_t seed, double fine_step_deg,
                                            double wide_step_deg,
                                            const sim::KitchenOptions& options) {
  auto scene = sim::MakeKitchen(options, seed);
  if (!scene.ok()) return scene.status();
  KitchenScan scan{*std::move(scene), {}};
  auto caster = sim::RayCaster::Create(scan.scene);
  if (!caster.ok()) return caster.status();
  const std::vector<ScanPose> plan = ScanPlan(scan.scene, options, fine_step_deg, wide_step_deg);
  for (size_t k = 0; k < plan.size(); ++k) {
    sim::LaserOptions laser;
    laser.fov_deg = plan[k].fov_deg;
    laser.angular_step_deg = laser.pitch_step_deg = plan[k].step_deg;
    laser.pitch_min_deg = plan[k].pitch_min_deg;
    laser.pitch_max_deg = plan[k].pitch_max_deg;
    laser.range_sigma = 0.003;
    laser.organized = false;
    laser.seed = seed * 131 + k;
    laser.threads = 2;
    auto out = sim::ScanLaser(**caster, plan[k].pose, laser);
    if (!out.ok()) return out.status();
    cloud::PointCloud& c = out->cloud;
    if (k == 0) {
      scan.cloud = c;
      continue;
    }
    scan.cloud.data.insert(scan.cloud.data.end(), c.data.begin(), c.data.end());
    scan.cloud.width += c.width;
    scan.cloud.row_step = scan.cloud.width * scan.cloud.point_step;
  }
  scan.cloud.height = 1;
  scan.cloud.sensor_origin = scan.scene.laser_pose;
  return scan;
}

// The map class (MapClasses index) of a kitchen label id (labels.h), as
// data/label_maps/sim_kitchen.txt groups them; -1 for none.
int32_t MapClassOf(int32_t label) {
  namespace k = sim::labels::kitchen;
  switch (label) {
    case k::kFloor:
      return MapClassIndex("floor");
    case k::kCeiling:
      return MapClassIndex("ceiling");
    case k::kWall:
      return MapClassIndex("wall");
    case k::kTable:
    case k::kCounter:
    case k::kShelf:
      return MapClassIndex("table");
    case k::kCupboard:
      return MapClassIndex("cupboard");
    case k::kDrawer:
      return MapClassIndex("drawer");
    case k::kOven:
    case k::kDishwasher:
    case k::kFridge:
      return MapClassIndex("appliance");
    case k::kSide:
      return MapClassIndex("side");
    case k::kHandle:
      return MapClassIndex("handle");
    case k::kKnob:
      return MapClassIndex("knob");
    default:
      return -1;
  }
}

// A scan as training data (points and map classes).
absl::StatusOr<TrainingScan> ToTrainingScan(const KitchenScan& scan, std::string source) {
  auto points = cloud::ReadPoints(scan.cloud);
  if (!points.ok()) return points.status();
  auto labels = cloud::ReadIntField(scan.cloud, "label");
  if (!labels.ok()) return labels.status();
  TrainingScan t{*std::move(points), {}, std::move(source)};
  t.classes.reserve(labels->size());
  for (int32_t l : *labels) t.classes.push_back(MapClassOf(l));
  return t;
}

}  // namespace percept::kitchen
