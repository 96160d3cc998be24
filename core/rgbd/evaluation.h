// Table I of the rgbd-mrf paper: pixel-wise precision and recall of wall,
// ground and object and the overall pixel accuracy, for the geometric
// baseline and for MRF settings under k-fold cross-validation (the paper:
// 5 folds, regularization lambda_normals = lambda_depth in {0, 0.2, 1.0}).
// Pixels with truth -1 are not scored; an `unknown` pixel counts as wrong.
// Folds are contiguous blocks of the frame list; each fold is labeled by a
// model trained on the other frames only, once per fold for all settings
// (the regularization weights act at inference only).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/eval/confusion.h"
#include "core/rgbd/geometric.h"
#include "core/rgbd/mrf.h"

namespace percept::rgbd {

struct TableRow {
  std::string name;
  eval::ConfusionMatrix matrix{{kClassNames.begin(), kClassNames.end()}};
  int frames = 0;
  double seconds_per_frame = 0;  // Labeling only.
  StageSeconds stages;           // Mean per frame (MRF rows).
};

struct MrfSetting {
  std::string name;
  std::optional<MrfWeights> weights;  // None: the trained model's (learned) weights.
};

absl::StatusOr<TableRow> EvaluateGeometric(const std::vector<LabeledFrame>& frames,
                                           const GeometricOptions& options, std::string name,
                                           const CancelToken& cancel = {});

// One row per setting. INVALID_ARGUMENT when folds < 2 or exceeds the frames.
absl::StatusOr<std::vector<TableRow>> CrossValidateMrf(const std::vector<LabeledFrame>& frames,
                                                       const MrfOptions& options,
                                                       const std::vector<MrfSetting>& settings,
                                                       int folds, const JobContext& job = {});

// The paper's three settings: strong (1.0), weak (0.2) and no regularization.
std::vector<MrfSetting> PaperSettings();

// {precision: {class: p}, recall: {...}, support: {...}, overall, frames,
//  seconds_per_frame, stages: {...}}
nlohmann::json RowJson(const TableRow& row);
// The table as text (percentages), like the paper's Table I.
std::string TableText(const std::string& title, const std::vector<TableRow>& rows);

}  // namespace percept::rgbd
