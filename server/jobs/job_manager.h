// Training jobs as long-running operations (the google.longrunning pattern):
// a job is queued at once and runs later on one of `max_concurrent` job
// threads (separate from the request workers, so training never delays
// labeling), reports progress, can be cancelled in any state, and ends
// SUCCEEDED, FAILED or CANCELLED.
//
// Every change of state or stage is written to <records_dir>/<id>.pb (a
// serialized v1::Job, replaced atomically). When the manager opens a records
// directory, a job it finds QUEUED or RUNNING was cut off by a crash or kill:
// it is recorded FAILED "interrupted by server restart" (ABORTED), never lost.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>
#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "percept/v1/perception.pb.h"

namespace percept::server {

class JobManager {
 public:
  struct Options {
    std::filesystem::path records_dir;
    int max_concurrent = 1;  // Jobs running at once (threads).
    int max_queued = 16;     // Jobs waiting; beyond it Submit is RESOURCE_EXHAUSTED.
  };

  // What a successful job produced.
  struct Outcome {
    uint64_t model_version = 0;
    std::map<std::string, double> metrics;
    std::string message;
  };

  // The job's work, run on a job thread: report progress and poll
  // cancellation through `context` (the manager stores every report in the
  // job), return the outcome or an error (CANCELLED when it stopped early).
  using Work =
      std::function<absl::StatusOr<Outcome>(absl::string_view job_id, const JobContext& context)>;

  // Called with the job after each change.
  using Listener = std::function<void(const v1::Job& job)>;

  static absl::StatusOr<std::unique_ptr<JobManager>> Open(Options options);
  // Shutdown("server shutting down"), then joins the job threads.
  ~JobManager();

  // Queues a job and returns it QUEUED. RESOURCE_EXHAUSTED when max_queued
  // jobs already wait; UNAVAILABLE after Shutdown.
  absl::StatusOr<v1::Job> Submit(v1::ModelKind kind, std::string model_name, Work work);

  absl::StatusOr<v1::Job> Get(absl::string_view id) const;  // NOT_FOUND when unknown.
  std::vector<v1::Job> List() const;                        // Oldest first.

  // QUEUED: CANCELLED at once. RUNNING: cancellation is requested and the job
  // ends CANCELLED when its work stops (or SUCCEEDED if it had already
  // committed). Finished: returned unchanged.
  absl::StatusOr<v1::Job> Cancel(absl::string_view id);

  // Calls `listener` now with the job, then after each change, until
  // Unsubscribe returns (after which it is never called again). Returns a
  // subscription id; NOT_FOUND for an unknown job.
  absl::StatusOr<uint64_t> Subscribe(absl::string_view id, Listener listener);
  void Unsubscribe(uint64_t subscription);

  // Stops taking jobs and cancels every queued and running one with
  // `reason`; does not wait (the destructor does).
  void Shutdown(absl::string_view reason);

 private:
  struct Entry {
    v1::Job job;
    Work work;
    CancelToken cancel;
  };
  struct Subscription {
    std::string job_id;
    Listener listener;
  };

  explicit JobManager(Options options);
  absl::Status LoadRecords();
  void RunLoop();
  void Run(const std::shared_ptr<Entry>& entry);
  // Applies `change` to the job under the lock, persists it when its state
  // or stage changed, then notifies listeners with the latest job.
  void Update(const std::shared_ptr<Entry>& entry, const std::function<void(v1::Job&)>& change);
  absl::Status Persist(const std::shared_ptr<Entry>& entry);  // Logs failures too.
  void Notify(const std::shared_ptr<Entry>& entry);
  std::filesystem::path RecordPath(absl::string_view id) const;

  const Options options_;
  mutable std::mutex mu_;  // Guards jobs_, queue_, stopping_ and every Entry::job.
  std::condition_variable cv_;
  std::map<std::string, std::shared_ptr<Entry>, std::less<>> jobs_;
  std::deque<std::shared_ptr<Entry>> queue_;
  bool stopping_ = false;
  std::string stop_reason_;

  std::mutex persist_mu_;  // Orders record writes.

  std::mutex listeners_mu_;  // Guards subscriptions_; held while listeners run.
  std::map<uint64_t, Subscription> subscriptions_;
  uint64_t next_subscription_ = 1;

  std::vector<std::thread> runners_;
};

// True for SUCCEEDED, FAILED and CANCELLED.
bool IsFinished(v1::Job::State state);

}  // namespace percept::server
