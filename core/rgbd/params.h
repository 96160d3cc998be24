// The options of both rgbd methods as KEY=VALUE text: TrainRequest
// parameters, the options map stored in the model protos and the CLI's
// --param. Keys (defaults in geometric.h and mrf.h):
//   MRF: words subsample steps_per_word region_size compactness depth_scale
//     slic_iterations slic_metric metric_size sift_size lab_weight
//     shape_radius surface_stride color shape geom prior normals depth
//     regularization (sets normals and depth) depth_delta depth_sigma
//     angle_bins laplace unknown_below neighbours_3d neighbour_radius
//     world_positions up_x up_y up_z height_edges level_height
//     learn_weights validation_share seed
//   geometric: voxel_size outlier_neighbours outlier_stddev ground_a
//     ground_b ground_c ground_d estimate_ground up_x up_y up_z
//     ground_search_deg ground_distance ground_normal_deg normal_smoothing
//     wall_distance wall_angle_deg wall_behind_share wall_min_area wall_cluster_tolerance max_walls
//     cluster_tolerance min_cluster_voxels plane_distance plane_angle_deg
//     min_plane_voxels
#pragma once

#include <map>
#include <string>

#include "absl/status/status.h"
#include "core/rgbd/geometric.h"
#include "core/rgbd/mrf.h"

namespace percept::rgbd {

using OptionMap = std::map<std::string, std::string>;

// Applies every key of `values` to `options` and validates the result;
// INVALID_ARGUMENT naming an unknown key (listing the valid ones), a
// malformed value or the first invalid field.
absl::Status SetMrfOptions(const OptionMap& values, MrfOptions* options);
absl::Status SetGeometricOptions(const OptionMap& values, GeometricOptions* options);

// Every key with its current value (round-trips through Set*Options).
OptionMap MrfOptionsMap(const MrfOptions& options);
OptionMap GeometricOptionsMap(const GeometricOptions& options);

}  // namespace percept::rgbd
