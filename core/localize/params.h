// The localizer's options as KEY=VALUE text: TrainRequest parameters, the
// options map stored in CascadeParams, LocalizeRequest.options and the
// CLI's --param. Keys and their fields (defaults in cascade.h, detect.h,
// localizer.h and training.h):
//   detection and matching (LocalizeOptions; stored with the model, a
//   request may override them): scale_factor min_neighbors grouping
//   (opencv | area | mode) max_stages joint_overlap dense joint_per_window
//   joint_similar
//   detect_threads depth_margin max_slide floor_height
//   (nan: unknown) yaw_starts refined_starts coarse_points coarse_survivors
//   coarse_prune_after merge_distance localize
//   coarse_iterations fine_iterations fine_point_to_plane gas_samples gas_t_max layer_gap
//   start_at_visible free_space_weight free_space_margin free_space_window
//   training (LocalizerTrainOptions): stages features_per_stage splits
//   min_hit_rate max_false_alarm max_trees_per_stage negatives_per_positive
//   criterion (squared_error | misclassification) tilted threads seed
//   mirror model_voxel
#pragma once

#include <map>
#include <string>

#include "absl/status/status.h"
#include "core/localize/localizer.h"
#include "core/localize/training.h"

namespace percept::localize {

using OptionMap = std::map<std::string, std::string>;

// Applies every key of `values` to `options` and validates the result;
// INVALID_ARGUMENT naming an unknown key (listing the valid ones), a
// malformed value or the first invalid field.
absl::Status SetLocalizeOptions(const OptionMap& values, LocalizeOptions* options);
absl::Status SetTrainOptions(const OptionMap& values, LocalizerTrainOptions* options);

// Every key with its current value (round-trips through Set*Options).
OptionMap LocalizeOptionsMap(const LocalizeOptions& options);
OptionMap TrainOptionsMap(const LocalizerTrainOptions& options);

// Splits `values` into the keys SetLocalizeOptions knows and the rest.
void SplitOptions(const OptionMap& values, OptionMap* localize, OptionMap* rest);

}  // namespace percept::localize
