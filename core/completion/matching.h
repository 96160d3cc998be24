// Entity matching (amn paper, section 3.2): ICP of an entity onto the
// reference entity of its sub-class, started from every alignment of the
// two oriented boxes that the boxes cannot tell apart, and the global
// optimisation of all poses of a sub-class that the paper suggests
// (RegisterMembers).
//
// Why not plain point-to-point ICP from the box alignment: entities of one
// kind seen from different places show different parts (a window left of
// the sensor shows its right reveal, one on the right its left reveal, and
// the part of the back seen through the opening moves with the view
// angle). Point-to-point ICP with a wide correspondence distance pulls the
// reveal seen on one side onto the opposite reveal of the reference and
// slides along the back until the seen patches overlap: 8-14 cm errors on
// the facade experiment. Here the depth along the box normal comes from the
// entities' depth profiles (view-independent: the frame and the back are
// at fixed depths), the refinement is point-to-plane (sliding along a
// plane costs nothing, so only structure across it - reveals, bars, the
// frame plane - moves the entity) with rotation locked until the
// correspondences are short, and every entity is registered onto the union
// of its nearest entities already registered, nearest first, and then once
// more onto its nearest others: entities on opposite sides of the sensor
// are tied together through those in between.
#pragma once

#include <memory>
#include <vector>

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
  // Point-to-plane refinement: translation only with correspondences up to
  // max_distance, then the full pose with correspondences up to twice and
  // then once fine_distance (metres).
  double fine_distance = 0.03;
  int fine_rotation = 1;  // 0: the fine stages move the translation only.
  // RegisterMembers: passes over the sub-class (1: each entity onto the
  // union of those registered before it; each further pass registers every
  // entity again onto the union of all the others).
  int passes = 2;
  // Starts and results are ranked by inlier share + coverage minus
  // rotation_prior x (rotation angle of the pose / pi): entities of one
  // kind in a scene mostly share their orientation (the windows of a
  // facade), while an occluded entity's box, nearly square, lines up as
  // well under a quarter turn. 0: no preference; 0.2 chosen on the
  // development seeds 1-6 of the facade experiment (0 / 0.1 / 0.2 / 0.3 /
  // 0.5: 25 / 21 / 13 / 12 / 15 of 134 window entities turned by more
  // than 0.3 rad; completeness 0.52 / 0.52 / 0.57 / 0.54 / 0.57).
  double rotation_prior = 0.2;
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
  // Starts are scored and refined on all cores (parallel.h); the result
  // does not depend on the threads.
  Match Align(const cloud::Points& entity, const OrientedBox& box) const;
  // Every refined start's result, the best first (what Align returns):
  // for a caller that can rule poses out by other evidence (completion.h
  // max_context_free). At least one.
  std::vector<Match> Candidates(const cloud::Points& entity, const OrientedBox& box) const;
  // The point-to-plane refinement alone (full pose, correspondences up to
  // twice and then once fine_distance), from `entity_to_reference`.
  Match Refine(const cloud::Points& entity, const Eigen::Isometry3f& entity_to_reference) const;
  // An upper bound on the inlier share that Align or Refine can return for
  // `entity` under any pose, in [0, 1]: an inlier lies within the inlier
  // distance of the reference, so all inliers fit in one ball of the
  // reference's radius (about its centroid) plus the inlier distance (and
  // 1 mm for rounding); the bound is the largest share of the entity's
  // voxelized points in 2 x 2 x 2 cells of a grid a little coarser than
  // that ball's diameter (any such ball touches at most that many). Lets a
  // caller skip matching an entity far larger than the reference (a wall
  // piece against the sub-class of small ones) when only a share above
  // some threshold would count.
  double MaxInlierShare(const cloud::Points& entity) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The poses of the members of one sub-class in the frame of members[0] (the
// reference; its pose is the identity): every other member is aligned
// (MatchTarget::Align) onto the union of the (up to 4, by box centre)
// nearest members registered so far, taken in the order of their box
// centres' distance to a registered one (nearest first, as neighbours are
// seen from similar angles; 4 keeps the cost linear in the sub-class);
// then options.passes - 1 times each member is refined onto the union of
// its 4 nearest others. Returns one Match per member.
std::vector<Match> RegisterMembers(const std::vector<cloud::Points>& members,
                                   const std::vector<OrientedBox>& boxes,
                                   const MatchOptions& options);

}  // namespace percept::completion
