// Train requests as jobs. PlanTraining checks a TrainRequest completely and
// at once, so Train answers a bad request synchronously and nothing bad is
// ever queued. RunTraining is the job's work: it reads the data
// ("reading"), trains the kind ("features", "optimizing", as the kind
// reports them), scores held-out data ("validating") and commits a new
// model version ("committing").
//
// Validation split. With several sources (inline clouds first, then files,
// each in request order) the last round(validation_fraction * n) sources are
// held out whole: at least one when the fraction is > 0, at most n - 1. With
// a single source a random validation_fraction of its labeled points is held
// out (fixed seed, so reruns agree). A fraction of 0 scores the training data.
// Metrics: overall_accuracy, macro_f1, f1/<class> (eval::ConfusionMatrix),
// training_points, validation_points.
//
// A kind that simulates its own training data (Kind::SimulatedLabelMap:
// CASCADE with sim_scans > 0) may be sent no clouds and no files; its
// model then has no validation metrics but validation_points 0.
//
// The training data digest is SHA-256 over every inline cloud's serialized
// message and every file's bytes, in source order.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/label_map.h"
#include "percept/v1/perception.pb.h"
#include "server/base/data_roots.h"
#include "server/jobs/job_manager.h"
#include "server/kinds/kind.h"
#include "server/store/model_store.h"

namespace percept::server {

struct TrainingPlan {
  const kinds::Kind* kind = nullptr;
  std::string model_name;
  kinds::Parameters parameters;
  double validation_fraction = 0;
  std::vector<v1::PointCloud> clouds;        // Inline; layout already validated.
  std::vector<std::filesystem::path> files;  // Canonical, inside the data roots.
  std::optional<cloud::LabelMap> label_map;  // Unset: every distinct label is a class.
};

// INVALID_ARGUMENT naming the field for any bad part of the request;
// UNIMPLEMENTED for a kind the server cannot train yet; PERMISSION_DENIED or
// NOT_FOUND for data paths outside the data roots or missing.
absl::StatusOr<TrainingPlan> PlanTraining(v1::TrainRequest request, const DataRoots& roots);

absl::StatusOr<JobManager::Outcome> RunTraining(const TrainingPlan& plan, ModelStore& store,
                                                absl::string_view job_id, const JobContext& job);

}  // namespace percept::server
