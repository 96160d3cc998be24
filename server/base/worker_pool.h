// A fixed set of threads running tasks from bounded FIFO queues: where the
// server's work (feature computation, labeling, store writes) runs, never
// on gRPC's threads.
//
// Work is queued per lane (the server uses one lane per RPC: "Label",
// "CompleteOcclusions", ...), each lane bounded by `queue_capacity` on its
// own, and idle threads take tasks from the lanes in turn. So a burst of
// slow requests of one kind fills only its own lane: requests of another
// kind are still accepted and served between them. TrySubmit never blocks;
// when a lane is full it refuses, and the caller answers RESOURCE_EXHAUSTED
// at once instead of building an unbounded backlog.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace percept::server {

class WorkerPool {
 public:
  // threads >= 1, queue_capacity >= 0 per lane (0: a task runs only when a
  // thread is idle).
  WorkerPool(std::string name, int threads, int queue_capacity);
  // Runs the tasks still queued, then joins the threads.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // False when `lane`'s queue is full (the task is dropped, not run).
  bool TrySubmit(std::string_view lane, std::function<void()> task);
  bool TrySubmit(std::function<void()> task) { return TrySubmit("", std::move(task)); }

  const std::string& name() const { return name_; }
  int queued() const;                       // Tasks waiting for a thread, all lanes.
  int queued(std::string_view lane) const;  // Tasks of `lane` waiting.
  // Waiting tasks per lane, for every lane that was ever used.
  std::map<std::string, int> QueuedByLane() const;
  int busy() const;  // Threads running a task.

 private:
  void Loop();
  // The next non-empty lane after the last one served (round robin).
  std::deque<std::function<void()>>* NextLane();

  const std::string name_;
  const int threads_;
  const int capacity_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<std::string, std::deque<std::function<void()>>, std::less<>> lanes_;
  std::string last_lane_;
  int waiting_ = 0;
  int busy_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace percept::server
