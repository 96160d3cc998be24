#include <memory>
#include <mutex>
#include <optional>

#include "server/handlers/handlers.h"
#include "server/jobs/training.h"

namespace percept::server::handlers {
namespace {

// Writes the job on every change, coalescing changes that arrive while a
// write is in flight, and finishes after writing a finished job.
class WatchReactor final : public grpc::ServerWriteReactor<v1::Job> {
 public:
  WatchReactor(JobManager& jobs, grpc::CallbackServerContext* context, const std::string& id)
      : jobs_(jobs), scope_(context, "WatchJob") {
    absl::StatusOr<uint64_t> subscription =
        scope_.Authorize().ok() ? jobs_.Subscribe(id, [this](const v1::Job& job) { OnJob(job); })
                                : absl::StatusOr<uint64_t>(scope_.Authorize());
    std::unique_lock lock(mu_);
    if (subscription.ok()) {
      subscription_ = *subscription;
    } else {
      finish_ = subscription.status();
    }
    if (!writing_) FinishIfDue(lock);
  }

  void OnWriteDone(bool ok) override {
    std::unique_lock lock(mu_);
    writing_ = false;
    if (!ok && !finish_) finish_ = absl::CancelledError("WatchJob: the client went away");
    if (!finish_ && IsFinished(written_.state())) finish_ = absl::OkStatus();
    if (pending_ && !finish_) {
      WriteNext(lock);
    } else {
      FinishIfDue(lock);
    }
  }

  void OnCancel() override {
    std::unique_lock lock(mu_);
    if (!finish_) finish_ = scope_.CancelledStatus();
    if (!writing_) FinishIfDue(lock);
  }

  void OnDone() override {
    if (subscription_) jobs_.Unsubscribe(*subscription_);
    delete this;
  }

 private:
  void OnJob(const v1::Job& job) {
    std::unique_lock lock(mu_);
    if (finish_) return;
    pending_ = job;
    if (!writing_) WriteNext(lock);
  }

  // Both are called with mu_ held and release it before calling into gRPC.
  void WriteNext(std::unique_lock<std::mutex>& lock) {
    written_ = *std::move(pending_);
    pending_.reset();
    writing_ = true;
    lock.unlock();
    StartWrite(&written_);
  }

  void FinishIfDue(std::unique_lock<std::mutex>& lock) {
    if (!finish_ || finished_) return;
    finished_ = true;
    const grpc::Status status = scope_.Finish(*finish_);
    lock.unlock();
    Finish(status);
  }

  JobManager& jobs_;
  CallScope scope_;
  std::mutex mu_;
  std::optional<uint64_t> subscription_;
  std::optional<v1::Job> pending_;
  v1::Job written_;
  bool writing_ = false;
  std::optional<absl::Status> finish_;  // Set once the stream should end.
  bool finished_ = false;
};

}  // namespace

absl::Status Train(const Services& s, const v1::TrainRequest& request, v1::Job* response) {
  auto plan = PlanTraining(request, *s.data_roots);
  if (!plan.ok()) return plan.status();
  auto shared = std::make_shared<const TrainingPlan>(*std::move(plan));
  ModelStore* store = s.store;
  auto job = s.jobs->Submit(request.kind(), request.model_name(),
                            [shared, store](absl::string_view id, const JobContext& context) {
                              return RunTraining(*shared, *store, id, context);
                            });
  if (!job.ok()) return job.status();
  *response = *std::move(job);
  return absl::OkStatus();
}

absl::Status GetJob(const Services& s, const v1::GetJobRequest& request, v1::Job* response) {
  auto job = s.jobs->Get(request.id());
  if (!job.ok()) return job.status();
  *response = *std::move(job);
  return absl::OkStatus();
}

absl::Status ListJobs(const Services& s, const v1::ListJobsRequest&,
                      v1::ListJobsResponse* response) {
  for (auto& job : s.jobs->List()) *response->add_jobs() = std::move(job);
  return absl::OkStatus();
}

absl::Status CancelJob(const Services& s, const v1::GetJobRequest& request, v1::Job* response) {
  auto job = s.jobs->Cancel(request.id());
  if (!job.ok()) return job.status();
  *response = *std::move(job);
  return absl::OkStatus();
}

grpc::ServerWriteReactor<v1::Job>* WatchJob(const Services& s, grpc::CallbackServerContext* context,
                                            const v1::GetJobRequest& request) {
  return new WatchReactor(*s.jobs, context, request.id());
}

}  // namespace percept::server::handlers
