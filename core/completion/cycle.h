// States of a deterministic iteration x_{k+1} = F(x_k), where F depends on
// the state alone (an ICP step of matching.cc: the correspondences, and so
// the step, are a function of the pose). Once a state repeats bit for bit,
// the sequence is periodic and the state after any later step is known
// without computing F again: ICP that oscillates between two sets of
// correspondences ends where it would have ended, at a fraction of the
// cost. States are compared by their bytes (T: a value without padding,
// such as Eigen's fixed-size types; -0.0 and 0.0 are different states).
#pragma once

#include <cstring>
#include <vector>

namespace percept::completion {

template <typename T>
class StateCycle {
 public:
  // Records x_k, k = the number of states added before; true when it equals
  // an earlier state (then nothing is recorded and StateAt answers).
  bool Add(const T& x) {
    for (size_t j = 0; j < states_.size(); ++j) {
      if (std::memcmp(&states_[j], &x, sizeof(T)) == 0) {
        start_ = j;
        period_ = states_.size() - j;
        return true;
      }
    }
    states_.push_back(x);
    return false;
  }
  // x_n for any n >= 0, once Add returned true (before that, for n below
  // the number of states added).
  const T& StateAt(size_t n) const {
    if (n < states_.size() || period_ == 0) return states_[n];
    return states_[start_ + (n - start_) % period_];
  }

 private:
  std::vector<T> states_;
  size_t start_ = 0, period_ = 0;
};

}  // namespace percept::completion
