// A Kinect-style structured-light RGB-D camera (640 x 480, depth registered
// to colour, fx = fy = 525 px, IR projector 7.5 cm from the camera).
//
// Model per pixel: depth z from disparity d = fx * baseline / z with
// Gaussian disparity noise of sigma_coefficient * fx * baseline pixels, so
// that the depth sigma is sigma_coefficient * z^2 (Khoshelham and Elberink
// 2012: 1.425e-3 per metre), then quantized to 1/disparity_subpixel pixel
// (Kinect: 1/8). Holes (NaN, label 0, artifact says why): points the
// projector cannot see (shadows beside occluding edges), glass, surfaces
// darker than dark_reflectance or at grazing incidence, specular metal with
// specular_hole_probability, and outside [min_range, max_range].
//
// Output: an organized 640 x 480 cloud with rgba, label, instance,
// artifact; images depth (mm) and rgb.
#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/sim/params.h"
#include "core/sim/ray_caster.h"
#include "core/sim/sensor.h"

namespace percept::sim {

struct KinectOptions {
  int width = 640;  // Pixels.
  int height = 480;
  double hfov_deg = 62.7;  // fx = 525 px at 640 px.
  double min_range = 0.5;  // Metres (depth z).
  double max_range = 5.0;
  double baseline = 0.075;                 // Projector - camera distance, metres.
  double sigma_coefficient = 1.425e-3;     // Depth sigma / z^2, per metre.
  int disparity_subpixel = 8;              // Disparity steps per pixel; 0: no quantization.
  double dark_reflectance = 0.05;          // Near-IR reflectance below which no depth.
  double grazing_cosine = 0.1;             // Incidence cosine below which no depth.
  double specular_hole_probability = 0.6;  // [0, 1]
  bool shadows = true;                     // Projector shadows (one extra ray per pixel).
  double color_noise = 0.01;               // Colour sigma, [0, 1] units.
  uint64_t seed = 1;
  int threads = 0;

  absl::Status Validate() const;
  ParamList Params();
};

// Captures a frame from `pose` (world <- camera optical frame).
absl::StatusOr<SensorOutput> CaptureKinect(const RayCaster& caster, const Eigen::Isometry3d& pose,
                                           const KinectOptions& options);

}  // namespace percept::sim
