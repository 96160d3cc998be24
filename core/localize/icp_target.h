// The data side of ICP (icp.h) prepared once: its finite points in a PCL
// kd-tree, for many alignments against the same points. The localizer
// aligns every detection from yaw_starts + refined_starts poses against one
// class model; building the model's tree once instead of per alignment
// saves that many tree builds (tens of thousands of points each).
// Besides the tree, the points binned in 1 cm cells (when the box needs at
// most 2^22 cells): ICP bounds each search by the distance to the point's
// previous pair, and a small bound reads a few cells instead of the tree;
// the pairs are the tree's (ties between equally distant points go to the
// lower index).
#pragma once

#include <memory>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"
#include "core/localize/icp.h"

namespace percept::localize {

class IcpTarget {
 public:
  explicit IcpTarget(const cloud::Points& data);
  // With one unit normal per point (zero: none): lets IcpOptions::point_to_plane
  // pair each point with the target's tangent plane instead of the point.
  IcpTarget(const cloud::Points& data, const cloud::Points& normals);
  ~IcpTarget();
  IcpTarget(const IcpTarget&) = delete;
  IcpTarget& operator=(const IcpTarget&) = delete;
  size_t size() const;  // Finite points.
  bool has_normals() const;

  struct Tree;
  const Tree& tree() const { return *tree_; }

 private:
  std::unique_ptr<Tree> tree_;
};

// Icp(model, data, ...) with `data` prepared; the same result.
absl::StatusOr<IcpResult> Icp(const cloud::Points& model, const IcpTarget& data,
                              const Eigen::Isometry3d& initial, const IcpOptions& options,
                              const CancelToken& cancel = {});

}  // namespace percept::localize
