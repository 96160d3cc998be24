// Simulated composite-sensor table settings (core/sim `tabletop` with the
// TOF sensor) as tabletop training views: the cloud, the registered colour
// and thermal images with their calibration, and per point the category
// (0 box .. 5 silverware, -1 none) and the object instance (-1 none).
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/sim/labels.h"
#include "core/sim/simulate.h"
#include "core/tabletop/categorizer.h"
#include "core/tabletop/scoring.h"

namespace percept::tabletop::testing {

inline const std::vector<std::string>& SimCategories() {
  static const std::vector<std::string> names = {"box", "plate",  "glass",
                                                 "mug", "bottle", "silverware"};
  return names;
}

struct SimView {
  cloud::PointCloud cloud;
  SceneImages images;
  std::vector<int32_t> category, instance;
  TrainingView View() const { return {&cloud, images, category, instance, "sim"}; }
};

// The image `name` ("rgb", "thermal": centi-kelvin to kelvin) with its camera.
inline std::optional<CameraImage> SimCamera(const sim::SensorOutput& out, const std::string& name) {
  for (const auto& image : out.images) {
    for (const auto& cam : out.cameras) {
      if (image.name != name || cam.name != image.camera) continue;
      CameraImage c;
      if (name == "thermal") {
        image.image.convertTo(c.image, CV_32FC1, 0.01);
      } else {
        c.image = image.image;
      }
      c.fx = cam.fx, c.fy = cam.fy, c.cx = cam.cx, c.cy = cam.cy;
      c.camera_in_cloud = cam.pose;
      return c;
    }
  }
  return std::nullopt;
}

inline absl::StatusOr<SimView> SimulateView(
    uint64_t seed, std::vector<std::pair<std::string, std::string>> params = {}) {
  auto s = sim::Simulate({"tabletop", "tof", seed, std::move(params)});
  if (!s.ok()) return s.status();
  SimView v;
  v.cloud = std::move(s->output.cloud);
  v.images.color = SimCamera(s->output, "rgb");
  v.images.thermal = SimCamera(s->output, "thermal");
  auto label = cloud::ReadIntField(v.cloud, "label");
  auto instance = ScoringInstances(v.cloud);
  if (!label.ok()) return label.status();
  if (!instance.ok()) return instance.status();
  using namespace sim::labels::tabletop;
  for (size_t i = 0; i < label->size(); ++i) {
    const int32_t l = (*label)[i], id = (*instance)[i];
    const bool object = l >= kBox && l <= kSilverware;
    v.category.push_back(object ? l - kBox : -1);
    v.instance.push_back(id == kUnscored ? kUnscored : object ? id : -1);
  }
  return v;
}

// Options for the simulated TOF views: world frame z up; 176 x 144 pixels,
// so an object has tens to hundreds of points (silverware the fewest).
inline CategorizerOptions SimOptions() {
  CategorizerOptions o;
  o.segmentation.up = Eigen::Vector3f::UnitZ();
  o.segmentation.min_cluster_points = 20;
  return o;
}

}  // namespace percept::tabletop::testing
