// Passive cameras of core/sim: a colour camera and a thermal camera, either
// stand-alone or registered to a range sensor (the composite sensor of the
// BLN tabletop paper: TOF + colour stereo + thermal, rigidly mounted with
// known extrinsics). Colour: the surface colour or texture lit by a lamp at
// the camera plus ambient light, glass blended with what lies behind it,
// specular highlights. Thermal: the surface temperature (glass is opaque in
// the long-wave infrared, so a glass shows its contents' temperature),
// background at the scene's ambient temperature, noise of `noise` kelvin.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/status/status.h"
#include "core/sim/params.h"
#include "core/sim/ray_caster.h"
#include "core/sim/sensor.h"

namespace percept::sim {

struct CameraOptions {
  int width = 640;  // Pixels.
  int height = 480;
  double hfov_deg = 58;  // Horizontal field of view, (0, 170).
  // Position of the camera in its reference sensor's optical frame, metres
  // (the extrinsics; orientations are equal, as rectified).
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double noise = 0.01;  // Colour: sigma in [0, 1] units; thermal: kelvin.

  absl::Status Validate(const std::string& name) const;
  // Fields under `prefix` ("rgb_", "thermal_"): width, height, hfov_deg,
  // offset_x, offset_y, offset_z, noise.
  ParamList Params(const std::string& prefix);
};

// The camera model of `options` mounted on a sensor at `sensor_pose`
// (world <- sensor optical frame).
CameraModel MountCamera(const std::string& name, const CameraOptions& options,
                        const Eigen::Isometry3d& sensor_pose);

// CV_8UC3 BGR image of the scene. `rays` accumulates the rays cast.
cv::Mat RenderColor(const RayCaster& caster, const CameraModel& camera, double noise, uint64_t seed,
                    int threads, uint64_t* rays);

// CV_32FC1 temperatures in degrees Celsius.
cv::Mat RenderThermal(const RayCaster& caster, const CameraModel& camera, double noise,
                      uint64_t seed, int threads, uint64_t* rays);

// CV_16UC1 centi-kelvin of a Celsius image (the PNG encoding).
cv::Mat ThermalToCentikelvin(const cv::Mat& celsius);

// Samples `image` (BGR 8-bit or float) at the projection of a world point
// into `camera`; false when it falls outside.
bool SampleColor(const cv::Mat& bgr, const CameraModel& camera, const Eigen::Vector3d& world,
                 uint32_t* rgba);
bool SampleFloat(const cv::Mat& image, const CameraModel& camera, const Eigen::Vector3d& world,
                 float* value);

}  // namespace percept::sim
