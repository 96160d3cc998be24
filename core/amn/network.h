// The graph of the AMN (amn paper, section 2, equation 1): nodes are points
// (or merged points), edges join each node to its k nearest neighbours,
// symmetrized (an edge when either end is among the other's k nearest),
// optionally limited to a radius.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"
#include "core/learn/alpha_expansion.h"

namespace percept::amn {

struct GraphOptions {
  int neighbours = 8;  // k, in [1, 64].
  double radius = 0;   // Metres; > 0 drops edges longer than this, 0 keeps all.

  absl::Status Validate() const;  // Names the first bad field.
};

struct Neighbourhood {
  learn::NodePairs edges;      // Each undirected edge once, i < j.
  std::vector<float> length;   // Per edge, metres.
  std::vector<float> spacing;  // Per node: mean distance to its k nearest, metres.
};

// kNN graph on a PCL kd-tree, queries on all hardware threads;
// O(N k log N). Points must be finite.
absl::StatusOr<Neighbourhood> BuildGraph(const cloud::Points& points, const GraphOptions& options);

}  // namespace percept::amn
