// percept train, percept jobs ...
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "clients/cli/commands.h"
#include "clients/cli/output.h"
#include "clients/cli/progress.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/cloud/proto_convert.h"

namespace percept::cli {
namespace {

struct TrainOptions {
  std::string kind;
  std::string name;
  std::vector<std::string> data;
  std::string label_map;
  std::vector<std::string> params;
  double validation_fraction = 0;
  bool server_side = false;
  bool wait = false;
};

bool Finished(const v1::Job& job) {
  return job.state() == v1::Job::SUCCEEDED || job.state() == v1::Job::FAILED ||
         job.state() == v1::Job::CANCELLED;
}

// Streams the job's progress to a bar on stderr until it ends; `job` ends as
// the last state seen (re-read with GetJob if the stream broke off).
grpc::Status Watch(v1::Perception::Stub& stub, const std::string& id, v1::Job* job) {
  ProgressBar bar;
  grpc::ClientContext context;
  v1::GetJobRequest request;
  request.set_id(id);
  auto reader = stub.WatchJob(&context, request);
  while (reader->Read(job)) bar.Update(*job);
  bar.Finish();
  grpc::Status status = reader->Finish();
  if (!status.ok() || Finished(*job)) return status;
  grpc::ClientContext get_context;
  SetDeadline(get_context, kControlDeadline);
  status = stub.GetJob(&get_context, request, job);
  if (status.ok() && !Finished(*job)) {
    return grpc::Status(grpc::StatusCode::ABORTED, absl::StrCat("job ", id, " stream ended while ",
                                                                v1::Job::State_Name(job->state())));
  }
  return status;
}

// Prints how the job ended; the exit code says whether it succeeded.
int Report(const v1::Job& job) {
  if (job.state() == v1::Job::SUCCEEDED) {
    std::printf("job %s SUCCEEDED: model %s version %llu\n", job.id().c_str(),
                job.model_name().c_str(), static_cast<unsigned long long>(job.model_version()));
    const std::map<std::string, double> metrics(job.metrics().begin(), job.metrics().end());
    for (const auto& [key, value] : metrics) std::printf("  %-24s %.4f\n", key.c_str(), value);
    return kOk;
  }
  if (job.state() == v1::Job::CANCELLED) {
    return Fail(grpc::Status(grpc::StatusCode::CANCELLED,
                             absl::StrCat("job ", job.id(), " was cancelled")));
  }
  const auto code = job.error_code() ? static_cast<grpc::StatusCode>(job.error_code())
                                     : grpc::StatusCode::UNKNOWN;
  return Fail(grpc::Status(code, absl::StrCat("job ", job.id(), " failed: ", job.error())));
}

// Fills the data and label map of `request` from the files; returns an exit
// code (kOk to go on).
int AddData(const TrainOptions& o, v1::TrainRequest& request) {
  if (o.server_side) {
    for (const auto& path : o.data) request.add_data_paths(path);
  } else {
    size_t points = 0;
    for (const auto& path : o.data) {
      auto cloud = cloud::ReadCloud(path);
      if (!cloud.ok()) return Fail(cloud.status());
      if (!cloud->HasField("label")) {
        return Fail(
            absl::InvalidArgumentError(absl::StrCat(path, " has no 'label' field to train on")));
      }
      points += cloud->size();
      cloud::ToProto(*cloud, request.add_clouds());
    }
    std::fprintf(stderr, "sending %zu clouds, %zu points, %.1f MB\n", o.data.size(), points,
                 request.ByteSizeLong() / 1e6);
  }
  if (o.label_map.empty()) return kOk;
  if (o.server_side && !std::filesystem::exists(o.label_map)) {
    request.set_label_map_path(o.label_map);
    return kOk;
  }
  auto map = cloud::LabelMap::Load(o.label_map);
  if (!map.ok()) return Fail(map.status());
  cloud::ToProto(*map, request.mutable_label_map());
  return kOk;
}

int Train(const Globals& globals, const TrainOptions& o) {
  auto kind = ParseKind(o.kind);
  if (!kind.ok()) return UsageError(kind.status().message());
  v1::TrainRequest request;
  request.set_kind(*kind);
  request.set_model_name(o.name);
  request.set_validation_fraction(o.validation_fraction);
  for (const auto& param : o.params) {
    const size_t eq = param.find('=');
    if (eq == std::string::npos || eq == 0) {
      return UsageError(absl::StrCat("--param '", param, "' is not KEY=VALUE"));
    }
    (*request.mutable_parameters())[param.substr(0, eq)] = param.substr(eq + 1);
  }
  if (const int code = AddData(o, request); code != kOk) return code;

  auto stub = Connect(globals.server);
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  v1::Job job;
  grpc::Status status = stub->Train(&context, request, &job);
  if (!status.ok()) return Fail(status);
  if (!o.wait) {
    std::printf("%s\n", job.id().c_str());
    return kOk;
  }
  std::fprintf(stderr, "job %s\n", job.id().c_str());
  status = Watch(*stub, job.id(), &job);
  if (!status.ok()) return Fail(status);
  return Report(job);
}

int JobsList(const Globals& globals) {
  auto stub = Connect(globals.server);
  grpc::ClientContext context;
  SetDeadline(context, kControlDeadline);
  v1::ListJobsResponse response;
  const grpc::Status status = stub->ListJobs(&context, v1::ListJobsRequest(), &response);
  if (!status.ok()) return Fail(status);
  std::cout << JobTable({response.jobs().begin(), response.jobs().end()});
  return kOk;
}

// GetJob or CancelJob, printing the job.
int JobsCall(const Globals& globals, const std::string& id, bool cancel) {
  auto stub = Connect(globals.server);
  grpc::ClientContext context;
  SetDeadline(context, kControlDeadline);
  v1::GetJobRequest request;
  request.set_id(id);
  v1::Job job;
  const grpc::Status status =
      cancel ? stub->CancelJob(&context, request, &job) : stub->GetJob(&context, request, &job);
  if (!status.ok()) return Fail(status);
  std::cout << JobDetails(job);
  return kOk;
}

int JobsWatch(const Globals& globals, const std::string& id) {
  auto stub = Connect(globals.server);
  v1::Job job;
  const grpc::Status status = Watch(*stub, id, &job);
  if (!status.ok()) return Fail(status);
  return Report(job);
}

}  // namespace

void AddTrainCommand(CLI::App& app, const Globals& globals, Action& action) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* train = app.add_subcommand("train", "Train a model on labeled clouds (a job)");
  train->footer(
      "The --data files are read here (.pcd .ply .xyz_label_conf .3d) and sent inline with the "
      "label map; with --server-side their paths are sent for the server to read under its "
      "--data-root directories. Prints the job id, or with --wait a progress bar on stderr and "
      "the job's metrics on stdout.\nExample: percept train --kind pointwise --name oakland "
      "--data a.xyz_label_conf b.xyz_label_conf --label-map data/label_maps/oakland5.txt --wait");
  train->add_option("--kind", o->kind, "Model kind: pointwise, amn, ... (case-insensitive)")
      ->required();
  train->add_option("--name", o->name, "Model name, [A-Za-z0-9][A-Za-z0-9._-]{0,63}")->required();
  train
      ->add_option("--data", o->data,
                   "Labeled cloud files (a 'label' field of raw ids); may be left out for a kind "
                   "that simulates its data (cascade with --param sim_scans=N)")
      ->expected(1, -1);
  train->add_option("--label-map", o->label_map,
                    "Label-map file: raw ids -> classes (default: each distinct id is a class). "
                    "With --server-side a path that does not exist here is sent for the server");
  train->add_option("--param", o->params, "Hyper-parameter KEY=VALUE of the kind (repeatable)");
  train
      ->add_option("--validation-fraction", o->validation_fraction,
                   "Share held out for validation metrics (0: validate on the training set)")
      ->check(CLI::Range(0.0, 0.9));
  train->add_flag("--server-side", o->server_side, "Send the --data paths instead of the clouds");
  train->add_flag("--wait", o->wait, "Watch the job to its end and print its metrics");
  train->callback(
      [&globals, o, &action] { action = [&globals, o] { return Train(globals, *o); }; });
}

void AddJobsCommand(CLI::App& app, const Globals& globals, Action& action) {
  CLI::App* jobs = app.add_subcommand("jobs", "List, show, cancel and watch training jobs");
  jobs->require_subcommand(1);
  auto id = std::make_shared<std::string>();
  jobs->add_subcommand("list", "List the server's jobs")->callback([&globals, &action] {
    action = [&globals] { return JobsList(globals); };
  });
  CLI::App* show = jobs->add_subcommand("show", "Show one job: state, progress, metrics, error");
  show->add_option("ID", *id, "Job id")->required();
  show->callback([&globals, id, &action] {
    action = [&globals, id] { return JobsCall(globals, *id, false); };
  });
  CLI::App* cancel = jobs->add_subcommand("cancel", "Cancel a queued or running job");
  cancel->add_option("ID", *id, "Job id")->required();
  cancel->callback([&globals, id, &action] {
    action = [&globals, id] { return JobsCall(globals, *id, true); };
  });
  CLI::App* watch = jobs->add_subcommand(
      "watch", "Show a job's progress until it ends; exit 0 only if it succeeded");
  watch->add_option("ID", *id, "Job id")->required();
  watch->callback(
      [&globals, id, &action] { action = [&globals, id] { return JobsWatch(globals, *id); }; });
}

}  // namespace percept::cli
