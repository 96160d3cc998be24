#include "core/base/job_context.h"

namespace percept {

CancelToken::CancelToken() : state_(std::make_shared<State>()) {}

CancelToken CancelToken::WithDeadline(Clock::time_point deadline) {
  CancelToken token;
  token.state_->deadline = deadline;
  return token;
}

void CancelToken::Cancel() const { state_->cancelled.store(true); }

bool CancelToken::Cancelled() const {
  if (state_->cancelled.load(std::memory_order_relaxed)) return true;
  return state_->deadline != Clock::time_point::max() &&
         Clock::now() >= state_->deadline;
}

}  // namespace percept
