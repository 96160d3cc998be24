// What every virtual sensor of core/sim returns, and the camera model they
// share. Clouds are in the world frame of the scene (metres) with
// `sensor_origin` set to the sensor's pose; besides x y z and the sensor's
// own channels every point carries its ground truth:
//   label     int32   class label id of the scene family (labels.h); 0 = none
//   instance  int32   object instance id (Scene::objects); 0 = stuff
//   artifact  uint8   Artifact below: why the point is off its surface or missing
// Organized clouds (cameras, the organized laser) keep a point per pixel or
// beam, with NaN coordinates, label 0 and instance 0 where nothing was
// measured (the artifact code still says why).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/cloud/point_cloud.h"

namespace percept::sim {

enum class Artifact : uint8_t {
  kNone = 0,
  kMixedPixel = 1,       // Laser mixed pixel / TOF flying pixel: range blended across a depth edge.
  kGlassDisplaced = 2,   // TOF return from glass, displaced through or below the support.
  kGlassSurface = 3,     // Return from a glass surface itself (weak).
  kSpecularStray = 4,    // Specular metal: a stray range.
  kShadowHole = 5,       // Kinect: the projector cannot see the point (no depth).
  kTransparentHole = 6,  // No depth through glass.
  kDarkHole = 7,         // Too little returned light (dark surface, grazing angle, far).
  kSpecularHole = 8,     // Specular surface reflected the light away.
};

// A pinhole camera (no distortion). Optical frame: x right, y down, z
// forward. Pixel (u, v) has its centre at integer coordinates.
struct CameraModel {
  std::string name;  // "tof", "rgb", "thermal", "kinect".
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;                   // Pixels.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // world <- optical frame.

  // Square pixels, principal point at the centre, horizontal field of view.
  static CameraModel FromFov(std::string name, int width, int height, double hfov_deg,
                             const Eigen::Isometry3d& pose);
  // Unit direction (world) of the ray through pixel (u, v).
  Eigen::Vector3f PixelRay(double u, double v) const;
  // Projects a world point; false when it is behind the camera. `pixel` is
  // (u, v), `depth` the z of the optical frame.
  bool Project(const Eigen::Vector3d& world, Eigen::Vector2d* pixel, double* depth) const;
};

struct NamedImage {
  std::string name;  // File stem: "depth", "amplitude", "rgb", "thermal", ...
  // CV_16UC1 depth in millimetres (0 = none), amplitude in sensor counts,
  // confidence in [0, 65535], thermal in centi-kelvin; CV_8UC3 BGR colour.
  cv::Mat image;
  std::string camera;  // CameraModel::name of the pixels' camera.
};

struct SensorOutput {
  std::string sensor;  // "laser", "tof", "kinect".
  cloud::PointCloud cloud;
  std::vector<NamedImage> images;
  std::vector<CameraModel> cameras;  // Intrinsics and extrinsics of every image.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // world <- sensor.
  uint64_t rays = 0;                                       // Rays cast to produce it (benchmarks).
};

}  // namespace percept::sim
