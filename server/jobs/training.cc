#include "server/jobs/training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/cloud/io.h"
#include "core/cloud/proto_convert.h"
#include "core/eval/confusion.h"
#include "server/base/sha256.h"
#include "server/base/status.h"

namespace percept::server {
namespace {

// Where each stage ends, as a fraction of the whole job.
constexpr double kReadingEnd = 0.1;
constexpr double kTrainingEnd = 0.8;
constexpr double kValidatingEnd = 0.95;
constexpr uint64_t kSplitSeed = 1;

struct Source {
  std::string name;
  cloud::PointCloud cloud;
};

absl::StatusOr<std::vector<Source>> ReadSources(const TrainingPlan& plan, const JobContext& job,
                                                Sha256& digest) {
  const size_t total = plan.clouds.size() + plan.files.size();
  std::vector<Source> sources;
  const auto report = [&](const std::string& name) {
    job.Report("reading", kReadingEnd * static_cast<double>(sources.size()) / total,
               absl::StrCat("read ", name));
  };
  for (size_t i = 0; i < plan.clouds.size(); ++i) {
    if (job.cancel.Cancelled()) return absl::CancelledError("cancelled while reading");
    digest.Update(plan.clouds[i].SerializeAsString());
    const std::string name = absl::StrCat("clouds[", i, "]");
    auto cloud = cloud::FromProto(plan.clouds[i]);
    if (!cloud.ok()) return Annotate(cloud.status(), name);
    sources.push_back({name, *std::move(cloud)});
    report(name);
  }
  for (const auto& path : plan.files) {
    if (job.cancel.Cancelled()) return absl::CancelledError("cancelled while reading");
    const std::string name = path.filename().string();
    if (auto status = digest.UpdateFile(path); !status.ok()) return status;
    auto cloud = cloud::ReadCloud(path.string());
    if (!cloud.ok()) return Annotate(cloud.status(), name);
    sources.push_back({name, *std::move(cloud)});
    report(name);
  }
  return sources;
}

absl::StatusOr<cloud::LabelMap> IdentityMap(const std::vector<Source>& sources) {
  std::set<int32_t> ids;
  for (const auto& source : sources) {
    auto labels = cloud::ReadIntField(source.cloud, "label");
    if (!labels.ok()) return Annotate(labels.status(), source.name);
    ids.insert(labels->begin(), labels->end());
  }
  return cloud::LabelMap::Identity(std::vector<int32_t>(ids.begin(), ids.end()));
}

int64_t CountLabeled(const cloud::LabeledCloud& item) {
  return std::count_if(item.labels.begin(), item.labels.end(), [](int32_t l) { return l >= 0; });
}

int64_t CountLabeled(const std::vector<cloud::LabeledCloud>& data) {
  int64_t count = 0;
  for (const auto& item : data) count += CountLabeled(item);
  return count;
}

struct Split {
  std::vector<cloud::LabeledCloud> train;
  std::vector<cloud::LabeledCloud> held_out;  // Empty: validate on `train`.
};

Split HoldOutPoints(cloud::LabeledCloud data, double fraction) {
  std::mt19937_64 rng(kSplitSeed);
  std::bernoulli_distribution pick(fraction);
  cloud::LabeledCloud held = data;
  held.source += " (held-out points)";
  for (size_t i = 0; i < data.labels.size(); ++i) {
    if (data.labels[i] < 0) continue;
    if (pick(rng)) {
      data.labels[i] = -1;
    } else {
      held.labels[i] = -1;
    }
  }
  Split split;
  split.train.push_back(std::move(data));
  if (CountLabeled(held) > 0) split.held_out.push_back(std::move(held));
  return split;
}

Split SplitData(std::vector<cloud::LabeledCloud> data, double fraction) {
  if (fraction <= 0 || data.empty()) return Split{std::move(data), {}};
  if (data.size() == 1) return HoldOutPoints(std::move(data.front()), fraction);
  const int n = static_cast<int>(data.size());
  const int held = std::clamp(static_cast<int>(std::lround(fraction * n)), 1, n - 1);
  Split split;
  for (int i = 0; i < n; ++i) {
    (i < n - held ? split.train : split.held_out).push_back(std::move(data[i]));
  }
  return split;
}

absl::StatusOr<std::map<std::string, double>> Validate(const kinds::Runtime& runtime,
                                                       const std::vector<std::string>& class_names,
                                                       const std::vector<cloud::LabeledCloud>& data,
                                                       const JobContext& job) {
  eval::ConfusionMatrix confusion(class_names);
  for (size_t i = 0; i < data.size(); ++i) {
    auto labeling = runtime.Label(data[i].cloud, job.cancel);
    if (!labeling.ok())
      return Annotate(labeling.status(), absl::StrCat("validating ", data[i].source));
    confusion.Add(data[i].labels, labeling->labels);
    job.Report(
        "validating",
        kTrainingEnd + (kValidatingEnd - kTrainingEnd) * static_cast<double>(i + 1) / data.size(),
        absl::StrCat("scored ", data[i].source));
  }
  std::map<std::string, double> metrics;
  metrics["overall_accuracy"] = confusion.OverallAccuracy();
  metrics["macro_f1"] = confusion.MacroF1();
  metrics["validation_points"] = static_cast<double>(confusion.total());
  for (int k = 0; k < confusion.num_classes(); ++k) {
    metrics["f1/" + class_names[k]] = confusion.Scores(k).f1;
  }
  return metrics;
}

}  // namespace

absl::StatusOr<TrainingPlan> PlanTraining(v1::TrainRequest request, const DataRoots& roots) {
  TrainingPlan plan;
  auto kind = kinds::FindKind(request.kind(), "kind");
  if (!kind.ok()) return kind.status();
  plan.kind = *kind;
  if (auto status = ValidateModelName(request.model_name(), "model_name"); !status.ok()) {
    return status;
  }
  plan.model_name = request.model_name();
  plan.parameters = kinds::Parameters(request.parameters().begin(), request.parameters().end());
  if (auto status = plan.kind->ValidateParameters(plan.parameters); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("parameters: ", status.message()));
  }
  plan.validation_fraction = request.validation_fraction();
  if (!std::isfinite(plan.validation_fraction) || plan.validation_fraction < 0 ||
      plan.validation_fraction >= 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("validation_fraction: %g is not in [0, 1)", plan.validation_fraction));
  }
  if (request.clouds().empty() && request.data_paths().empty() &&
      !plan.kind->SimulatedLabelMap(plan.parameters)) {
    return absl::InvalidArgumentError("clouds, data_paths: no training data given");
  }
  for (int i = 0; i < request.clouds_size(); ++i) {
    const std::string field = absl::StrCat("clouds[", i, "]");
    auto cloud = cloud::FromProto(request.clouds(i));
    if (!cloud.ok()) return Annotate(cloud.status(), field);
    if (cloud->empty()) return absl::InvalidArgumentError(field + ": the cloud has no points");
    if (!cloud->HasField("label")) {
      return absl::InvalidArgumentError(field + ": a training cloud needs a 'label' field");
    }
  }
  for (int i = 0; i < request.data_paths_size(); ++i) {
    auto path = roots.Resolve(request.data_paths(i), absl::StrCat("data_paths[", i, "]"));
    if (!path.ok()) return path.status();
    plan.files.push_back(*std::move(path));
  }
  const bool inline_map = request.label_map().classes_size() > 0;
  if (inline_map && !request.label_map_path().empty()) {
    return absl::InvalidArgumentError("label_map, label_map_path: give one of them, not both");
  }
  if (inline_map) {
    auto map = cloud::FromProto(request.label_map());
    if (!map.ok()) return Annotate(map.status(), "label_map");
    plan.label_map = *std::move(map);
  } else if (!request.label_map_path().empty()) {
    auto path = roots.Resolve(request.label_map_path(), "label_map_path");
    if (!path.ok()) return path.status();
    auto map = cloud::LabelMap::Load(path->string());
    if (!map.ok()) return Annotate(map.status(), "label_map_path");
    plan.label_map = *std::move(map);
  }
  plan.clouds.assign(std::make_move_iterator(request.mutable_clouds()->begin()),
                     std::make_move_iterator(request.mutable_clouds()->end()));
  return plan;
}

absl::StatusOr<JobManager::Outcome> RunTraining(const TrainingPlan& plan, ModelStore& store,
                                                absl::string_view job_id, const JobContext& job) {
  Sha256 digest;
  auto sources = ReadSources(plan, job, digest);
  if (!sources.ok()) return sources.status();
  // A kind simulating its own data (no sources) uses that data's map.
  const std::optional<cloud::LabelMap> simulated = plan.kind->SimulatedLabelMap(plan.parameters);
  const bool simulated_only = sources->empty() && simulated.has_value();
  absl::StatusOr<cloud::LabelMap> map =
      plan.label_map   ? absl::StatusOr<cloud::LabelMap>(*plan.label_map)
      : simulated_only ? absl::StatusOr<cloud::LabelMap>(*simulated)
                       : IdentityMap(*sources);
  if (!map.ok()) return map.status();
  std::vector<cloud::LabeledCloud> data;
  for (auto& source : *sources) {
    auto labeled = cloud::ApplyLabelMap(std::move(source.cloud), *map, source.name);
    if (!labeled.ok()) return Annotate(labeled.status(), source.name);
    data.push_back(*std::move(labeled));
  }
  sources->clear();
  if (!simulated_only && CountLabeled(data) == 0) {
    return absl::InvalidArgumentError("no training point has a label of the label map");
  }

  Split split = SplitData(std::move(data), plan.validation_fraction);
  const int64_t training_points = CountLabeled(split.train);
  JobContext training{job.cancel, [&](std::string_view stage, double f, std::string_view message) {
                        job.Report(stage, kReadingEnd + (kTrainingEnd - kReadingEnd) * f, message);
                      }};
  const auto train_start = std::chrono::steady_clock::now();
  auto model = plan.kind->Train(split.train, map->class_names(), plan.parameters, training);
  if (!model.ok()) return model.status();
  (*model->mutable_info()->mutable_training_stats())["seconds"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - train_start).count();

  auto runtime = plan.kind->Load(*model);
  if (!runtime.ok()) return Annotate(runtime.status(), "the trained model does not load");
  const auto& validation = split.held_out.empty() ? split.train : split.held_out;
  // Nothing to score when the kind simulated all its data.
  auto metrics = validation.empty() ? absl::StatusOr<std::map<std::string, double>>(
                                          std::map<std::string, double>{{"validation_points", 0}})
                                    : Validate(**runtime, map->class_names(), validation, job);
  if (!metrics.ok()) return metrics.status();
  (*metrics)["training_points"] = static_cast<double>(training_points);

  if (job.cancel.Cancelled()) return absl::CancelledError("cancelled before committing");
  job.Report("committing", kValidatingEnd, "writing the model");
  v1::ModelInfo* info = model->mutable_info();
  info->set_training_data_digest(digest.HexDigest());
  info->set_job_id(std::string(job_id));
  (*info->mutable_hyper_parameters())["validation_fraction"] =
      absl::StrFormat("%g", plan.validation_fraction);
  info->mutable_validation_metrics()->insert(metrics->begin(), metrics->end());
  cloud::ToProto(*map, model->mutable_label_map());
  auto committed = store.Commit(plan.model_name, *std::move(model));
  if (!committed.ok()) return committed.status();
  JobManager::Outcome outcome;
  outcome.model_version = (*committed)->info.version();
  outcome.metrics = *std::move(metrics);
  outcome.message = absl::StrCat("committed ", plan.model_name, ":", outcome.model_version);
  return outcome;
}

}  // namespace percept::server
