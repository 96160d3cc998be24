// Training and test samples from labeled scans: the image box of every
// object instance in a rendered view (the bounding rect of the pixels
// whose point carries the instance id, widened to the class's base-window
// aspect), whether it is a usable sample, and the patches the cascades
// learn from. Works on any cloud with `label` and `instance` fields (the
// simulator's ground truth, or hand-labeled scans).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/localize/render.h"

namespace percept::localize {

struct ObjectClass {
  int32_t label = 0;
  std::string name;
  int width = 20, height = 20;  // Base window of its cascades, pixels.
};

// The cascade paper's four objects with the label ids of the simulator's
// localization family: chair 10 (16 x 24), kurt 11 (20 x 20), volksbot 12
// (20 x 20), person 13 (12 x 30).
std::vector<ObjectClass> DefaultClasses();

// An object's 3D box (world <- object pose, centre and size in the object
// frame): lets TruthBoxes tell occluded and cut-off objects.
struct ObjectBox {
  int32_t instance = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero(), size = Eigen::Vector3d::Zero();
};

struct TruthBox {
  int32_t instance = 0;
  int32_t label = 0;
  int class_index = -1;  // Into the classes given.
  cv::Rect box;          // Widened to the class aspect.
  int pixels = 0;        // Pixels showing the instance.
  // A usable sample: inside the image, at least the base window's size,
  // and (with 3D boxes) not occluded or cut: its pixel rect spans >= 60 %
  // of the projected 3D box's height and >= 40 % of its width.
  bool valid = false;
};

// One TruthBox per instance of the classes in `view`. labels/instances:
// per point of the rendered cloud.
std::vector<TruthBox> TruthBoxes(const RenderedView& view, const std::vector<int32_t>& labels,
                                 const std::vector<int32_t>& instances,
                                 const std::vector<ObjectClass>& classes,
                                 const std::vector<ObjectBox>& boxes = {});

// `rect` widened (about its centre) to width : height.
cv::Rect AspectBox(const cv::Rect& rect, int width, int height);

// The patch of `image` under `box` (clipped to the image), resized to
// width x height.
cv::Mat Patch(const cv::Mat& image, const cv::Rect& box, int width, int height);

// Intersection over union.
double Overlap(const cv::Rect& a, const cv::Rect& b);

}  // namespace percept::localize
