// The job lifecycle with hand-written work: queued, running, progress,
// success, failure, cancellation in each state, a full queue, shutdown, and
// records that survive (or are marked interrupted by) a restart.
#include "server/jobs/job_manager.h"

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "tests/server/test_util.h"

namespace percept::server {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::TempDir;

// Work that blocks until released (or cancelled), reporting progress.
class Blocker {
 public:
  JobManager::Work Work(uint64_t version = 7) {
    return [this, version](absl::string_view,
                           const JobContext& job) -> absl::StatusOr<JobManager::Outcome> {
      job.Report("optimizing", 0.5, "half way");
      {
        std::unique_lock lock(mu_);
        started_ = true;
        cv_.notify_all();
        while (!released_ && !job.cancel.Cancelled()) cv_.wait_for(lock, 5ms);
      }
      if (job.cancel.Cancelled()) return absl::CancelledError("stopped");
      return JobManager::Outcome{version, {{"overall_accuracy", 0.97}}, "committed"};
    };
  }
  void WaitStarted() {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [this] { return started_; });
  }
  void Release() {
    std::lock_guard lock(mu_);
    released_ = true;
    cv_.notify_all();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool started_ = false, released_ = false;
};

class JobManagerTest : public ::testing::Test {
 protected:
  std::unique_ptr<JobManager> Open(const fs::path& dir, int max_queued = 4) {
    auto jobs =
        JobManager::Open({.records_dir = dir, .max_concurrent = 1, .max_queued = max_queued});
    EXPECT_TRUE(jobs.ok()) << jobs.status();
    return *std::move(jobs);
  }
  v1::Job WaitFor(JobManager& jobs, const std::string& id, v1::Job::State state) {
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < deadline) {
      auto job = jobs.Get(id);
      if (job.ok() && job->state() == state) return *job;
      std::this_thread::sleep_for(2ms);
    }
    ADD_FAILURE() << id << " never reached " << v1::Job::State_Name(state);
    return {};
  }
  fs::path Records() const { return dir_.path() / "jobs"; }

  TempDir dir_;
};

TEST_F(JobManagerTest, RunsQueuedJobToSuccessAndStreamsEveryChange) {
  auto jobs = Open(Records());
  Blocker blocker;
  auto job = jobs->Submit(v1::POINTWISE, "oak", blocker.Work());
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->state(), v1::Job::QUEUED);
  EXPECT_EQ(job->model_name(), "oak");
  EXPECT_TRUE(job->has_created());

  std::mutex mu;
  std::vector<v1::Job> seen;
  auto subscription = jobs->Subscribe(job->id(), [&](const v1::Job& j) {
    std::lock_guard lock(mu);
    seen.push_back(j);
  });
  ASSERT_TRUE(subscription.ok());
  blocker.WaitStarted();
  const v1::Job running = WaitFor(*jobs, job->id(), v1::Job::RUNNING);
  EXPECT_EQ(running.stage(), "optimizing");
  EXPECT_DOUBLE_EQ(running.fraction(), 0.5);
  EXPECT_TRUE(running.has_started());
  blocker.Release();
  const v1::Job done = WaitFor(*jobs, job->id(), v1::Job::SUCCEEDED);
  // The record is written before listeners hear of the change.
  for (int i = 0; i < 5000; ++i) {
    std::lock_guard lock(mu);
    if (!seen.empty() && seen.back().state() == v1::Job::SUCCEEDED) break;
    std::this_thread::sleep_for(1ms);
  }
  jobs->Unsubscribe(*subscription);
  EXPECT_EQ(done.model_version(), 7u);
  EXPECT_DOUBLE_EQ(done.metrics().at("overall_accuracy"), 0.97);
  EXPECT_DOUBLE_EQ(done.fraction(), 1.0);
  EXPECT_TRUE(done.has_finished());

  std::lock_guard lock(mu);
  ASSERT_GE(seen.size(), 3u);
  EXPECT_EQ(seen.back().state(), v1::Job::SUCCEEDED);
  bool saw_running = false;
  for (const auto& j : seen) saw_running |= j.state() == v1::Job::RUNNING;
  EXPECT_TRUE(saw_running);
  EXPECT_EQ(jobs->List().size(), 1u);
}

TEST_F(JobManagerTest, CancelWhileRunningEndsCancelled) {
  auto jobs = Open(Records());
  Blocker blocker;
  auto job = jobs->Submit(v1::POINTWISE, "oak", blocker.Work());
  ASSERT_TRUE(job.ok());
  blocker.WaitStarted();
  auto cancelled = jobs->Cancel(job->id());
  ASSERT_TRUE(cancelled.ok());
  const v1::Job done = WaitFor(*jobs, job->id(), v1::Job::CANCELLED);
  EXPECT_EQ(done.model_version(), 0u);
  EXPECT_EQ(done.error_code(), static_cast<int>(absl::StatusCode::kCancelled));
  // Cancelling a finished job changes nothing.
  EXPECT_EQ(jobs->Cancel(job->id())->state(), v1::Job::CANCELLED);
}

TEST_F(JobManagerTest, CancelWhileQueuedNeverRuns) {
  auto jobs = Open(Records());
  Blocker first;
  auto running = jobs->Submit(v1::POINTWISE, "oak", first.Work());
  first.WaitStarted();
  bool ran = false;
  auto queued = jobs->Submit(
      v1::POINTWISE, "oak",
      [&](absl::string_view, const JobContext&) -> absl::StatusOr<JobManager::Outcome> {
        ran = true;
        return JobManager::Outcome{};
      });
  ASSERT_TRUE(queued.ok());
  auto cancelled = jobs->Cancel(queued->id());
  ASSERT_TRUE(cancelled.ok());
  EXPECT_EQ(cancelled->state(), v1::Job::CANCELLED);
  first.Release();
  WaitFor(*jobs, running->id(), v1::Job::SUCCEEDED);
  jobs.reset();
  EXPECT_FALSE(ran);
}

TEST_F(JobManagerTest, FailuresAndExceptionsEndFailedWithTheirCode) {
  auto jobs = Open(Records());
  auto failing = jobs->Submit(
      v1::POINTWISE, "oak",
      [](absl::string_view, const JobContext& job) -> absl::StatusOr<JobManager::Outcome> {
        job.Report("reading", 0.05, "");
        return absl::InvalidArgumentError("scan.pcd: no 'label' field");
      });
  auto throwing =
      jobs->Submit(v1::POINTWISE, "oak",
                   [](absl::string_view, const JobContext&) -> absl::StatusOr<JobManager::Outcome> {
                     throw std::runtime_error("boom");
                   });
  const v1::Job failed = WaitFor(*jobs, failing->id(), v1::Job::FAILED);
  EXPECT_EQ(failed.error(), "scan.pcd: no 'label' field");
  EXPECT_EQ(failed.error_code(), static_cast<int>(absl::StatusCode::kInvalidArgument));
  EXPECT_EQ(failed.message(), "failed during reading");
  const v1::Job thrown = WaitFor(*jobs, throwing->id(), v1::Job::FAILED);
  EXPECT_EQ(thrown.error_code(), static_cast<int>(absl::StatusCode::kInternal));
  EXPECT_EQ(thrown.error(), "training job: boom");
}

TEST_F(JobManagerTest, FullQueueIsResourceExhausted) {
  auto jobs = Open(Records(), /*max_queued=*/1);
  Blocker blocker;
  auto running = jobs->Submit(v1::POINTWISE, "oak", blocker.Work());
  blocker.WaitStarted();
  EXPECT_TRUE(jobs->Submit(v1::POINTWISE, "oak", blocker.Work()).ok());
  EXPECT_EQ(jobs->Submit(v1::POINTWISE, "oak", blocker.Work()).status().code(),
            absl::StatusCode::kResourceExhausted);
  blocker.Release();
}

TEST_F(JobManagerTest, UnknownJobsAreNotFound) {
  auto jobs = Open(Records());
  EXPECT_EQ(jobs->Get("job-nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(jobs->Cancel("job-nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(jobs->Subscribe("job-nope", [](const v1::Job&) {}).status().code(),
            absl::StatusCode::kNotFound);
}

TEST_F(JobManagerTest, JobsCutOffByACrashAreFailedAfterRestart) {
  auto jobs = Open(Records());
  Blocker blocker;
  auto running = jobs->Submit(v1::POINTWISE, "oak", blocker.Work());
  blocker.WaitStarted();
  WaitFor(*jobs, running->id(), v1::Job::RUNNING);
  auto queued = jobs->Submit(v1::POINTWISE, "pine", blocker.Work());
  // The records as a kill -9 would leave them: one RUNNING, one QUEUED.
  const fs::path crashed = dir_.path() / "crashed";
  fs::copy(Records(), crashed);
  blocker.Release();

  auto restarted = Open(crashed);
  for (const auto& id : {running->id(), queued->id()}) {
    auto job = restarted->Get(id);
    ASSERT_TRUE(job.ok()) << job.status();
    EXPECT_EQ(job->state(), v1::Job::FAILED);
    EXPECT_EQ(job->error(), "interrupted by server restart");
    EXPECT_EQ(job->error_code(), static_cast<int>(absl::StatusCode::kAborted));
    EXPECT_TRUE(job->has_finished());
  }
  EXPECT_EQ(restarted->Get(running->id())->message(),
            "interrupted by server restart during optimizing");
  restarted.reset();
  EXPECT_EQ(Open(crashed)->Get(running->id())->state(), v1::Job::FAILED);  // Recorded so.
}

TEST_F(JobManagerTest, FinishedJobsSurviveRestart) {
  std::string id;
  {
    auto jobs = Open(Records());
    Blocker blocker;
    blocker.Release();
    id = jobs->Submit(v1::POINTWISE, "oak", blocker.Work(3))->id();
    WaitFor(*jobs, id, v1::Job::SUCCEEDED);
  }
  auto jobs = Open(Records());
  auto job = jobs->Get(id);
  ASSERT_TRUE(job.ok());
  EXPECT_EQ(job->state(), v1::Job::SUCCEEDED);
  EXPECT_EQ(job->model_version(), 3u);
}

TEST_F(JobManagerTest, ShutdownCancelsQueuedAndRunningJobs) {
  auto jobs = Open(Records());
  Blocker blocker;
  auto running = jobs->Submit(v1::POINTWISE, "oak", blocker.Work());
  blocker.WaitStarted();
  auto queued = jobs->Submit(v1::POINTWISE, "oak", blocker.Work());
  jobs->Shutdown("server shutting down");
  EXPECT_EQ(jobs->Submit(v1::POINTWISE, "oak", blocker.Work()).status().code(),
            absl::StatusCode::kUnavailable);
  const v1::Job stopped = WaitFor(*jobs, running->id(), v1::Job::CANCELLED);
  EXPECT_EQ(stopped.error(), "server shutting down");
  EXPECT_EQ(jobs->Get(queued->id())->state(), v1::Job::CANCELLED);
  jobs.reset();
  auto restarted = Open(Records());
  EXPECT_EQ(restarted->Get(running->id())->state(), v1::Job::CANCELLED);
}

}  // namespace
}  // namespace percept::server
