#include "server/base/worker_pool.h"

#include <algorithm>
#include <utility>

namespace percept::server {

WorkerPool::WorkerPool(std::string name, int threads, int queue_capacity)
    : name_(std::move(name)),
      threads_(std::max(1, threads)),
      capacity_(std::max(0, queue_capacity)) {
  workers_.reserve(threads_);
  for (int i = 0; i < threads_; ++i) workers_.emplace_back([this] { Loop(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& worker : workers_) worker.join();
}

bool WorkerPool::TrySubmit(std::string_view lane, std::function<void()> task) {
  {
    std::lock_guard lock(mu_);
    if (stopping_) return false;
    auto it = lanes_.find(lane);
    if (it == lanes_.end())
      it = lanes_.emplace(std::string(lane), std::deque<std::function<void()>>()).first;
    const bool thread_idle = busy_ + waiting_ < threads_;
    if (!thread_idle && static_cast<int>(it->second.size()) >= capacity_) return false;
    it->second.push_back(std::move(task));
    ++waiting_;
  }
  cv_.notify_one();
  return true;
}

int WorkerPool::queued() const {
  std::lock_guard lock(mu_);
  return waiting_;
}

int WorkerPool::queued(std::string_view lane) const {
  std::lock_guard lock(mu_);
  const auto it = lanes_.find(lane);
  return it == lanes_.end() ? 0 : static_cast<int>(it->second.size());
}

std::map<std::string, int> WorkerPool::QueuedByLane() const {
  std::lock_guard lock(mu_);
  std::map<std::string, int> depths;
  for (const auto& [lane, tasks] : lanes_) depths[lane] = static_cast<int>(tasks.size());
  return depths;
}

int WorkerPool::busy() const {
  std::lock_guard lock(mu_);
  return busy_;
}

std::deque<std::function<void()>>* WorkerPool::NextLane() {
  auto it = lanes_.upper_bound(last_lane_);
  for (size_t tried = 0; tried < lanes_.size(); ++tried, ++it) {
    if (it == lanes_.end()) it = lanes_.begin();
    if (!it->second.empty()) {
      last_lane_ = it->first;
      return &it->second;
    }
  }
  return nullptr;
}

void WorkerPool::Loop() {
  std::unique_lock lock(mu_);
  while (true) {
    cv_.wait(lock, [this] { return stopping_ || waiting_ > 0; });
    if (waiting_ == 0) return;
    auto* lane = NextLane();
    auto task = std::move(lane->front());
    lane->pop_front();
    --waiting_;
    ++busy_;
    lock.unlock();
    task();
    lock.lock();
    --busy_;
  }
}

}  // namespace percept::server
