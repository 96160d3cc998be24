// The helpers of the matching stage: ForEachIndex (parallel.h) calls every
// index once on any number of threads; StateCycle (cycle.h) answers the
// state after any step of a cycling iteration as iterating would.
#include <atomic>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/parallel.h"
#include "core/completion/cycle.h"

namespace percept::completion {
namespace {

TEST(ForEachIndex, CallsEveryIndexOnceOnAnyNumberOfThreads) {
  for (int threads : {0, 1, 2, 3, 8}) {
    for (size_t n : {0u, 1u, 2u, 7u, 100u}) {
      std::vector<std::atomic<int>> calls(n);
      ForEachIndex(
          n, [&](size_t i) { ++calls[i]; }, threads);
      for (size_t i = 0; i < n; ++i)
        EXPECT_EQ(calls[i].load(), 1) << threads << " " << n << " " << i;
    }
  }
}

TEST(ForEachIndex, NestedCallsComplete) {
  std::atomic<int> sum{0};
  ForEachIndex(
      4,
      [&](size_t i) {
        ForEachIndex(
            5, [&](size_t j) { sum += static_cast<int>(i * 5 + j); }, 2);
      },
      2);
  EXPECT_EQ(sum.load(), 190);  // 0 + 1 + ... + 19.
}

// x -> (x * x + 3) mod 31: from 5 a cycle of period 4 (5, 28, 12, 23),
// from 0 a tail (0, 3) into it.
int Step(int x) { return (x * x + 3) % 31; }

TEST(StateCycle, TheStateAfterAnyStepIsThatOfIterating) {
  for (int start : {5, 0, 1, 30}) {
    std::vector<int> truth = {start};
    for (int k = 0; k < 200; ++k) truth.push_back(Step(truth.back()));
    StateCycle<int> states;
    int x = start;
    size_t added = 0;
    while (!states.Add(x)) x = Step(x), ++added;
    ASSERT_LE(added, 31u) << start;  // 31 states at most before one repeats.
    for (size_t n = 0; n < truth.size(); ++n)
      EXPECT_EQ(states.StateAt(n), truth[n]) << start << " " << n;
  }
}

TEST(StateCycle, StatesAreComparedByTheirBytes) {
  StateCycle<float> states;
  EXPECT_FALSE(states.Add(0.0f));
  EXPECT_FALSE(states.Add(-0.0f));  // Equal as numbers, not as states.
  EXPECT_FALSE(states.Add(1.5f));
  EXPECT_TRUE(states.Add(-0.0f));
  EXPECT_EQ(states.StateAt(3), 0.0f);  // x3 = x1: the cycle -0, 1.5.
  EXPECT_TRUE(std::signbit(states.StateAt(3)));
  EXPECT_EQ(states.StateAt(4), 1.5f);
  EXPECT_FALSE(std::signbit(states.StateAt(0)));
}

}  // namespace
}  // namespace percept::completion
