// Cancellation and progress reporting for long-running work (training,
// inference, ICP). Core code polls `Cancelled()` in its loops and reports
// progress; the server wires both to a training job or a request deadline.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string_view>

namespace percept {

// Shared, thread-safe cancellation flag with an optional deadline. Copies
// share state: cancelling one cancels all.
class CancelToken {
 public:
  using Clock = std::chrono::steady_clock;

  CancelToken();
  // A token that also counts as cancelled once `deadline` has passed.
  static CancelToken WithDeadline(Clock::time_point deadline);

  void Cancel() const;
  bool Cancelled() const;

 private:
  struct State {
    std::atomic<bool> cancelled{false};
    Clock::time_point deadline = Clock::time_point::max();
  };
  std::shared_ptr<State> state_;
};

// Progress of a long operation: a stage name, the fraction of the whole
// operation done in [0, 1], and a human-readable message.
using ProgressFn = std::function<void(std::string_view stage, double fraction,
                                      std::string_view message)>;

// What long-running core functions receive: stop when cancelled, report
// progress (the callback may be empty).
struct JobContext {
  CancelToken cancel;
  ProgressFn progress;

  void Report(std::string_view stage, double fraction,
              std::string_view message = {}) const {
    if (progress) progress(stage, fraction, message);
  }
};

}  // namespace percept
