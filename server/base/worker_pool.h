// A fixed set of threads running tasks from a bounded FIFO queue: where the
// server's work (feature computation, labeling, store writes) runs, never
// on gRPC's threads. TrySubmit never blocks; when `queue_capacity` tasks are
// already waiting it refuses, and the caller answers RESOURCE_EXHAUSTED at
// once instead of building an unbounded backlog.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace percept::server {

class WorkerPool {
 public:
  // threads >= 1, queue_capacity >= 0 (0: a task runs only when a thread is idle).
  WorkerPool(std::string name, int threads, int queue_capacity);
  // Runs the tasks still queued, then joins the threads.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // False when the queue is full (the task is dropped, not run).
  bool TrySubmit(std::function<void()> task);

  const std::string& name() const { return name_; }
  int queued() const;  // Tasks waiting for a thread.
  int busy() const;    // Threads running a task.

 private:
  void Loop();

  const std::string name_;
  const int threads_;
  const int capacity_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  int busy_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace percept::server
