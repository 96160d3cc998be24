// A time-of-flight camera (MESA SwissRanger SR4000 class: 176 x 144 pixels,
// 43.6 x 34.6 degree field of view, 5 m non-ambiguity range at 30 MHz) with
// an optional colour and thermal camera registered to it - the composite
// sensor of the BLN tabletop paper.
//
// Model per pixel (radial range r, incidence cosine c, near-IR reflectance
// rho): amplitude A = amplitude_at_1m * rho * c / r^2 (with relative noise
// amplitude_noise); no return below min_amplitude; range noise sigma =
// sigma_reference * reference_amplitude / A, at most max_sigma (noise grows
// as amplitude falls); confidence = A / (A + confidence_half_amplitude),
// lowered on artefacts. Artefacts: flying pixels at occluding edges (ranges
// blended between foreground and background); glass returns points
// displaced 2-20 cm behind the surface that supports it (below a table)
// with glass_displaced_probability, a weak return from the glass itself
// with glass_surface_probability, otherwise the light passes; specular
// metal gives low confidence and, with specular_stray_probability, a stray
// range.
//
// Output: an organized 176 x 144 cloud with amplitude, confidence, rgba and
// temperature (sampled from the registered cameras), label, instance,
// artifact; images depth (mm), amplitude, confidence, rgb and thermal.
#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/sim/camera.h"
#include "core/sim/params.h"
#include "core/sim/ray_caster.h"
#include "core/sim/sensor.h"

namespace percept::sim {

struct TofOptions {
  int width = 176;  // Pixels (SR4000).
  int height = 144;
  double hfov_deg = 43.6;  // Horizontal field of view (vertical follows: 34.6 at 176 x 144).
  double min_range = 0.1;  // Metres.
  double max_range = 5.0;  // Non-ambiguity range, metres (30 MHz).
  double amplitude_at_1m = 20000;     // Counts from a white target, normal incidence, at 1 m.
  double sigma_reference = 0.004;     // Range sigma, metres, at reference_amplitude (SR4000: 4 mm).
  double reference_amplitude = 5000;  // Counts (white target at 2 m).
  double max_sigma = 0.2;             // Metres.
  double min_amplitude = 40;          // Counts; weaker pixels return nothing.
  double amplitude_noise = 0.02;      // Relative sigma.
  double confidence_half_amplitude = 400;     // Counts at which confidence is 0.5.
  double flying_pixel_probability = 0.6;      // Share of edge pixels that fly, [0, 1].
  double flying_pixel_min_gap = 0.05;         // Depth step that makes an edge, metres.
  double glass_displaced_probability = 0.45;  // [0, 1]
  double glass_surface_probability = 0.2;     // [0, 1]; the rest passes through.
  double glass_min_displacement = 0.02;       // Metres behind the support.
  double glass_max_displacement = 0.2;
  double glass_amplitude_factor = 0.3;      // Amplitude of glass returns, relative.
  double specular_stray_probability = 0.3;  // [0, 1]
  double specular_stray_range = 0.3;        // Stray ranges uniform within +- this, metres.
  double specular_confidence_factor = 0.05;
  bool registered_cameras = true;  // Render the colour and thermal cameras.
  // Composite sensor: colour camera 6 cm right of the TOF, thermal 6 cm left.
  CameraOptions rgb{640, 480, 50, Eigen::Vector3d(0.06, 0, 0), 0.01};
  CameraOptions thermal{320, 240, 45, Eigen::Vector3d(-0.06, 0, 0), 0.1};
  uint64_t seed = 1;  // Noise seed.
  int threads = 0;    // 0: one per core.

  absl::Status Validate() const;
  ParamList Params();
};

// Captures a frame from `pose` (world <- TOF optical frame).
absl::StatusOr<SensorOutput> CaptureTof(const RayCaster& caster, const Eigen::Isometry3d& pose,
                                        const TofOptions& options);

}  // namespace percept::sim
