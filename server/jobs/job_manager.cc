#include "server/jobs/job_manager.h"

#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <random>
#include <system_error>

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/base/durable_file.h"
#include "server/base/status.h"

namespace percept::server {
namespace fs = std::filesystem;
using google::protobuf::util::TimeUtil;

namespace {

std::string NewJobId() {
  static std::mutex mu;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(mu);
  return absl::StrFormat("job-%016x", rng());
}

}  // namespace

bool IsFinished(v1::Job::State state) {
  return state == v1::Job::SUCCEEDED || state == v1::Job::FAILED || state == v1::Job::CANCELLED;
}

JobManager::JobManager(Options options) : options_(std::move(options)) {}

absl::StatusOr<std::unique_ptr<JobManager>> JobManager::Open(Options options) {
  if (auto status = CreateDirectoriesDurably(options.records_dir); !status.ok()) return status;
  std::unique_ptr<JobManager> manager(new JobManager(std::move(options)));
  if (auto status = CatchExceptions("job records", [&] { return manager->LoadRecords(); });
      !status.ok()) {
    return status;
  }
  for (int i = 0; i < std::max(1, manager->options_.max_concurrent); ++i) {
    manager->runners_.emplace_back([m = manager.get()] { m->RunLoop(); });
  }
  return manager;
}

JobManager::~JobManager() {
  Shutdown("server shutting down");
  for (auto& runner : runners_) runner.join();
}

fs::path JobManager::RecordPath(absl::string_view id) const {
  return options_.records_dir / absl::StrCat(id, ".pb");
}

absl::Status JobManager::LoadRecords() {
  std::error_code error;
  std::vector<std::shared_ptr<Entry>> interrupted;
  for (const auto& file : fs::directory_iterator(options_.records_dir, error)) {
    const fs::path& path = file.path();
    if (path.extension() == ".tmp") {
      fs::remove(path, error);
      continue;
    }
    if (path.extension() != ".pb") continue;
    auto bytes = ReadFileToString(path);
    auto entry = std::make_shared<Entry>();
    if (!bytes.ok() || !entry->job.ParseFromString(*bytes) || entry->job.id().empty()) {
      spdlog::warn("jobs: ignoring unreadable record {}", path.string());
      continue;
    }
    if (!IsFinished(entry->job.state())) interrupted.push_back(entry);
    jobs_[entry->job.id()] = entry;
  }
  if (error) return ErrnoStatus(error.value(), "list", options_.records_dir);
  for (const auto& entry : interrupted) {
    v1::Job& job = entry->job;
    spdlog::warn("jobs: {} was {} when the server stopped; marking it FAILED", job.id(),
                 v1::Job::State_Name(job.state()));
    job.set_state(v1::Job::FAILED);
    job.set_error("interrupted by server restart");
    job.set_error_code(static_cast<int>(absl::StatusCode::kAborted));
    job.set_message(absl::StrCat("interrupted by server restart during ", job.stage()));
    *job.mutable_finished() = TimeUtil::GetCurrentTime();
    Persist(entry).IgnoreError();
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::Job> JobManager::Submit(v1::ModelKind kind, std::string model_name, Work work) {
  {
    std::lock_guard lock(mu_);
    if (stopping_) return absl::UnavailableError("the server is shutting down; no new jobs");
    if (static_cast<int>(queue_.size()) >= options_.max_queued) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "the training queue is full (", queue_.size(), " jobs waiting); retry later"));
    }
  }
  auto entry = std::make_shared<Entry>();
  entry->work = std::move(work);
  v1::Job& job = entry->job;
  job.set_id(NewJobId());
  job.set_state(v1::Job::QUEUED);
  job.set_kind(kind);
  job.set_model_name(std::move(model_name));
  job.set_stage("queued");
  job.set_message("waiting for a job slot");
  *job.mutable_created() = TimeUtil::GetCurrentTime();
  if (auto status = Persist(entry); !status.ok()) return status;
  v1::Job result;
  {
    std::lock_guard lock(mu_);
    jobs_[job.id()] = entry;
    queue_.push_back(entry);
    result = job;
  }
  cv_.notify_one();
  spdlog::info("jobs: {} queued ({} {})", result.id(), v1::ModelKind_Name(kind),
               result.model_name());
  return result;
}

absl::StatusOr<v1::Job> JobManager::Get(absl::string_view id) const {
  std::lock_guard lock(mu_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) return absl::NotFoundError(absl::StrCat("job '", id, "' not found"));
  return it->second->job;
}

std::vector<v1::Job> JobManager::List() const {
  std::vector<v1::Job> jobs;
  {
    std::lock_guard lock(mu_);
    for (const auto& [id, entry] : jobs_) jobs.push_back(entry->job);
  }
  std::sort(jobs.begin(), jobs.end(), [](const v1::Job& a, const v1::Job& b) {
    if (a.created() != b.created()) return a.created() < b.created();
    return a.id() < b.id();
  });
  return jobs;
}

absl::StatusOr<v1::Job> JobManager::Cancel(absl::string_view id) {
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard lock(mu_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return absl::NotFoundError(absl::StrCat("job '", id, "' not found"));
    entry = it->second;
  }
  Update(entry, [&](v1::Job& job) {
    if (job.state() == v1::Job::QUEUED) {
      std::erase(queue_, entry);
      entry->work = nullptr;
      job.set_state(v1::Job::CANCELLED);
      job.set_message("cancelled before it started");
      *job.mutable_finished() = TimeUtil::GetCurrentTime();
    } else if (job.state() == v1::Job::RUNNING) {
      entry->cancel.Cancel();
      job.set_message("cancellation requested");
    }
  });
  return Get(id);
}

absl::StatusOr<uint64_t> JobManager::Subscribe(absl::string_view id, Listener listener) {
  std::lock_guard lock(listeners_mu_);
  auto job = Get(id);
  if (!job.ok()) return job.status();
  const uint64_t subscription = next_subscription_++;
  listener(*job);
  subscriptions_[subscription] = Subscription{std::string(id), std::move(listener)};
  return subscription;
}

void JobManager::Unsubscribe(uint64_t subscription) {
  std::lock_guard lock(listeners_mu_);
  subscriptions_.erase(subscription);
}

void JobManager::Shutdown(absl::string_view reason) {
  std::vector<std::shared_ptr<Entry>> active;
  {
    std::lock_guard lock(mu_);
    if (stopping_) return;
    stopping_ = true;
    stop_reason_ = std::string(reason);
    for (const auto& [id, entry] : jobs_) {
      if (!IsFinished(entry->job.state())) active.push_back(entry);
    }
  }
  cv_.notify_all();
  if (!active.empty())
    spdlog::info("jobs: cancelling {} job(s): {}", active.size(), std::string(reason));
  for (const auto& entry : active) {
    Update(entry, [&](v1::Job& job) {
      if (job.state() == v1::Job::QUEUED) {
        std::erase(queue_, entry);
        entry->work = nullptr;
        job.set_state(v1::Job::CANCELLED);
        job.set_error(std::string(reason));
        job.set_error_code(static_cast<int>(absl::StatusCode::kCancelled));
        job.set_message(absl::StrCat("cancelled: ", reason));
        *job.mutable_finished() = TimeUtil::GetCurrentTime();
      } else if (job.state() == v1::Job::RUNNING) {
        entry->cancel.Cancel();
        job.set_message(absl::StrCat("cancelling: ", reason));
      }
    });
  }
}

void JobManager::RunLoop() {
  while (true) {
    std::shared_ptr<Entry> entry;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      entry = queue_.front();
      queue_.pop_front();
    }
    Run(entry);
  }
}

void JobManager::Run(const std::shared_ptr<Entry>& entry) {
  Work work;
  std::string id;
  Update(entry, [&](v1::Job& job) {
    if (job.state() != v1::Job::QUEUED) return;
    work = std::move(entry->work);
    id = job.id();
    job.set_state(v1::Job::RUNNING);
    job.set_stage("starting");
    job.clear_message();
    *job.mutable_started() = TimeUtil::GetCurrentTime();
  });
  if (!work) return;
  spdlog::info("jobs: {} running", id);
  JobContext context;
  context.cancel = entry->cancel;
  context.progress = [this, entry](std::string_view stage, double fraction,
                                   std::string_view message) {
    Update(entry, [&](v1::Job& job) {
      job.set_stage(std::string(stage));
      job.set_fraction(std::clamp(fraction, 0.0, 1.0));
      job.set_message(std::string(message));
    });
  };
  absl::StatusOr<Outcome> outcome;
  const absl::Status status = CatchExceptions("training job", [&] {
    outcome = work(id, context);
    return outcome.status();
  });
  work = nullptr;
  Update(entry, [&](v1::Job& job) {
    *job.mutable_finished() = TimeUtil::GetCurrentTime();
    if (status.ok()) {
      job.set_state(v1::Job::SUCCEEDED);
      job.set_stage("done");
      job.set_fraction(1.0);
      job.set_model_version(outcome->model_version);
      job.mutable_metrics()->insert(outcome->metrics.begin(), outcome->metrics.end());
      job.set_message(outcome->message);
    } else if (entry->cancel.Cancelled() || absl::IsCancelled(status)) {
      const std::string why = stopping_ ? stop_reason_ : "cancelled by request";
      job.set_state(v1::Job::CANCELLED);
      job.set_error(why);
      job.set_error_code(static_cast<int>(absl::StatusCode::kCancelled));
      job.set_message(absl::StrCat("cancelled during ", job.stage(), ": ", why));
    } else {
      job.set_state(v1::Job::FAILED);
      job.set_error(std::string(status.message()));
      job.set_error_code(static_cast<int>(status.code()));
      job.set_message(absl::StrCat("failed during ", job.stage()));
    }
  });
  const auto job = Get(id);
  spdlog::info("jobs: {} {} {}", id, v1::Job::State_Name(job->state()),
               status.ok() ? job->message() : status.ToString());
}

void JobManager::Update(const std::shared_ptr<Entry>& entry,
                        const std::function<void(v1::Job&)>& change) {
  bool persist = false;
  {
    std::lock_guard lock(mu_);
    const auto state = entry->job.state();
    const std::string stage = entry->job.stage();
    change(entry->job);
    persist = entry->job.state() != state || entry->job.stage() != stage;
  }
  if (persist) Persist(entry).IgnoreError();
  Notify(entry);
}

absl::Status JobManager::Persist(const std::shared_ptr<Entry>& entry) {
  std::lock_guard persist_lock(persist_mu_);
  std::string bytes, id;
  {
    std::lock_guard lock(mu_);
    bytes = entry->job.SerializeAsString();
    id = entry->job.id();
  }
  auto status = ReplaceFileAtomically(RecordPath(id), bytes);
  if (!status.ok()) spdlog::error("jobs: cannot record {}: {}", id, status.ToString());
  return status;
}

void JobManager::Notify(const std::shared_ptr<Entry>& entry) {
  std::lock_guard listeners_lock(listeners_mu_);
  v1::Job job;
  {
    std::lock_guard lock(mu_);
    job = entry->job;
  }
  for (const auto& [subscription, sub] : subscriptions_) {
    if (sub.job_id == job.id()) sub.listener(job);
  }
}

}  // namespace percept::server
