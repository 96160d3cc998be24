// The adjusted Rand index of two clusterings of the same items (Hubert and
// Arabie 1985): 1 for identical partitions (up to renaming), about 0 for
// independent ones, negative below chance. Used to score sub-classes
// against true object kinds (amn paper, section 3.1).
#pragma once

#include <vector>

#include "absl/status/statusor.h"

namespace percept::eval {

// INVALID_ARGUMENT when the sizes differ or there are fewer than two items.
// When both partitions are trivial in the same way (one cluster, or all
// singletons) the index is 1.
absl::StatusOr<double> AdjustedRandIndex(const std::vector<int>& a, const std::vector<int>& b);

}  // namespace percept::eval
