// Entities (amn paper, section 3.1): the contiguous regions of the points
// that carry one label, found by region growing over a kd-tree (PCL's
// Euclidean cluster extraction).
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"

namespace percept::completion {

struct EntityRegion {
  int32_t label = -1;             // Class index.
  std::vector<uint32_t> indices;  // Into the input points, ascending.
};

// The regions of every class in `classes`: points of one label closer than
// `tolerance` metres are joined (tolerance 0: three times the median
// nearest-neighbour spacing of the class's points, so that the default
// follows the scan's resolution); regions with fewer than `min_points`
// points are dropped. `labels` holds one class index per point (-1: none);
// non-finite points are skipped. Regions come ordered by class, then by
// their first point.
absl::StatusOr<std::vector<EntityRegion>> FindEntities(const cloud::Points& points,
                                                       const std::vector<int32_t>& labels,
                                                       const std::vector<int32_t>& classes,
                                                       double tolerance, int min_points,
                                                       const CancelToken& cancel = {});

}  // namespace percept::completion
