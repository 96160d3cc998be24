// Entity matching (amn paper, section 3.2): ICP (PCL) of an entity onto the
// reference entity of its sub-class, started from every alignment of the
// two oriented boxes that the boxes cannot tell apart.
#pragma once

#include <memory>

#include <Eigen/Geometry>

#include "core/cloud/point_cloud.h"
#include "core/completion/shape.h"

namespace percept::completion {

struct MatchOptions {
  double voxel = 0.03;         // Metres: both clouds are voxel-averaged for matching.
  double max_distance = 0.15;  // ICP correspondence distance, metres (at least 2 x inliers').
  int iterations = 30;         // ICP iterations per start.
  // A matched point is an inlier within this, metres; 0: 1.5 times the
  // reference's median point spacing (voxelized), at least 2 cm, so that
  // sparse scans of far objects still match.
  double inlier_distance = 0;
  int refined_starts = 3;  // The best starts by inlier share get ICP.
};

struct Match {
  Eigen::Isometry3f entity_to_reference = Eigen::Isometry3f::Identity();
  double inlier_share = 0;  // Of the entity's (voxelized) points, in [0, 1].
  double rms = 0;           // Of the inliers' distances, metres.
};

// A reference entity prepared for many matches.
class MatchTarget {
 public:
  MatchTarget(const cloud::Points& reference, const OrientedBox& box, const MatchOptions& options);
  ~MatchTarget();
  MatchTarget(MatchTarget&&) noexcept;

  // Starts: the entity's box frame onto the reference's under the 8
  // rotations that map the box's plane of its two longest axes onto
  // itself (identity, the three half-turns, and the quarter turns about
  // the shortest axis with a flip), each with the boxes' centres, or one
  // side along each long axis, brought together (9 anchors), since a
  // partly occluded entity has a smaller box that lines up with the
  // reference along its unoccluded sides only. Every start is scored by
  // its inlier share; the best `refined_starts` are refined by ICP and the
  // best result (inlier share, then rms) returned.
  // The winner is then refined by ICP at a third of the voxel size.
  Match Align(const cloud::Points& entity, const OrientedBox& box) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace percept::completion
