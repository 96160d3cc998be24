#include "core/eval/adjusted_rand.h"

#include <gtest/gtest.h>

namespace percept::eval {
namespace {

TEST(AdjustedRandTest, IdenticalPartitionsUpToRenamingScoreOne) {
  EXPECT_DOUBLE_EQ(*AdjustedRandIndex({0, 0, 1, 1, 2}, {7, 7, 3, 3, 5}), 1.0);
}

TEST(AdjustedRandTest, KnownValue) {
  // Contingency [[2, 1], [0, 2]]: index 2, rows 3 + 1 = 4, cols 1 + 3 = 4,
  // expected 4 * 4 / 10 = 1.6, max 4: (2 - 1.6) / (4 - 1.6) = 1/6.
  EXPECT_NEAR(*AdjustedRandIndex({0, 0, 0, 1, 1}, {0, 0, 1, 1, 1}), 1.0 / 6, 1e-12);
}

TEST(AdjustedRandTest, SplittingOneKindLowersTheIndex) {
  const double split = *AdjustedRandIndex({0, 0, 0, 0, 1, 1, 1, 1}, {0, 0, 2, 2, 1, 1, 1, 1});
  EXPECT_GT(split, 0.3);
  EXPECT_LT(split, 0.9);
}

TEST(AdjustedRandTest, BadInputIsAnError) {
  EXPECT_FALSE(AdjustedRandIndex({0, 1}, {0}).ok());
  EXPECT_FALSE(AdjustedRandIndex({0}, {0}).ok());
}

}  // namespace
}  // namespace percept::eval
