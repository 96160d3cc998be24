// Occlusion completion (amn paper, section 3): the points of each class to
// complete are split into entities (contiguous regions, 3.1), the entities
// of a class into sub-classes by their box features (3.1), the entities of
// a sub-class are matched onto one reference by ICP (3.2) and merged into
// the sub-class prototype, whose mesh (3.3) replaces every entity at its
// pose. A class with a single entity (a wall) keeps its own mesh.
//
// Beyond the paper: entity boxes and features are taken in the entity's
// dominant plane (shape.h: a window's depth seen through the glass varies
// with the view angle). Every feature cluster of two entities or more is a
// sub-class, its members matched onto its medoid for their poses. An
// occluded entity has a smaller box than the others of its kind, so its
// features may put it alone; such an entity is matched against the
// reference of every sub-class and joins the one it fits best when at
// least min_inlier_share of its points lie on that reference after ICP;
// pieces of one object cut apart by an occluder land on the same place of
// the reference and are merged into one entity.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"
#include "core/completion/free_space.h"
#include "core/completion/matching.h"
#include "core/completion/mesh.h"
#include "core/completion/mixed_pixels.h"
#include "core/completion/shape.h"

namespace percept::completion {

struct Options {
  // Entities: region growing distance (metres; 0: three times the median
  // point spacing, entities.h) and the smallest entity.
  double tolerance = 0;
  int min_points = 30;
  // Entity boxes (shape.h FitPlaneBox): RANSAC inlier distance of the
  // dominant plane, metres (about three times the range noise).
  double plane_distance = 0.03;
  // Sub-classes: single-linkage growth in the feature space of shape.h
  // (distance below subclass_threshold joins two entities). The features
  // are logs of sizes and an edge ratio, so the threshold is relative:
  // 0.25 joins entities whose sizes differ by up to about 28 %, at any
  // scale. Chosen on the development seeds 1-6 of the facade experiment
  // (adjusted Rand index 0.88-0.93 there over two runs, against 0.85-0.90
  // for 0.2, measured while the amn's labels still changed with its
  // learning threads from run to run; docs/benchmarks/completion.sh).
  double subclass_threshold = 0.25;
  MatchOptions match;
  // To join a sub-class by matching, in (0, 1]. Development seeds 1-6
  // with max_context_free 0.1: 0.7 / 0.75 / 0.8 gave completeness 0.583 /
  // 0.583 / 0.540, accuracy 0.588 / 0.588 / 0.614; without the visibility
  // check 0.75 and 0.8 gave the same figures (0.558, 0.584): the check
  // refuses the wrong kinds that a lower threshold lets in.
  double min_inlier_share = 0.75;
  // A member of a feature cluster that fits its cluster's reference with
  // an inlier share under refit_share is matched like an entity alone
  // (completion.cc Assign), in [0, 1]; 0: it stays. Occluded pieces of
  // one size cluster in feature space though each shows another part (or
  // another kind of window). Development seeds 1-6: 0 / 0.4 / 0.6 gave
  // completeness 0.463 / 0.517 / 0.515, accuracy 0.528 / 0.537 / 0.546,
  // adjusted Rand index 0.886 / 0.936 / 0.919; 0.8 (min_inlier_share)
  // moved complete windows that fit their row at 0.77 out (0.858).
  double refit_share = 0.4;
  // Visibility of joins (beyond the paper; with a viewpoint and
  // free_space.margin > 0). An entity's context is the scan's points of
  // other classes within context_ring metres around its box in its plane
  // and within its depth extent (plus 0.1 m, so that an occluder in front
  // stays out): for a window, the wall around its opening. An entity
  // placed at another's pose takes its context along, and the context of
  // a true match lands where the scan saw a surface; a single window
  // placed on one half of a double one puts the wall beside it into the
  // double's opening, where the beams went on (free_space.h). An entity
  // alone in feature space joins a sub-class only by a pose (of
  // MatchTarget::Candidates) that leaves at most max_context_free of its
  // context (voxel-averaged at the match voxel), placed at the (up to 4)
  // members of the sub-class nearest the entity, in free space at most of
  // them. 1: off. Development seeds 1-6 of the facade experiment (amn on
  // one thread, min_inlier_share 0.75; off / 0.1 / 0.15 / 0.2):
  // completeness 0.558 / 0.583 / 0.583 / 0.573, accuracy 0.584 / 0.588 /
  // 0.588 / 0.581, adjusted Rand index 0.925 / 0.930 / 0.930 / 0.930.
  // Checking the members kept in their feature cluster too moved
  // misplaced ones out but lowered the index to 0.89.
  double context_ring = 0.3;
  double max_context_free = 0.1;
  // The sensor position (world), when the cloud comes from one viewpoint
  // (the cloud's sensor origin). Then points whose surface normal (PCA of
  // their 10 nearest entity points) is more than veil_angle degrees from
  // the ray to the viewpoint are veil points - mixed pixels, ranges blended
  // across a depth edge, which lie on sheets along the rays, so their
  // position and orientation change with the view - and are left out of
  // matching and prototypes (they stay in entities, boxes and features).
  // Not set or veil_angle 90: every point is used.
  std::optional<Eigen::Vector3f> viewpoint;
  double veil_angle = 80;
  // With a viewpoint, the mixed pixels of mixed_pixels.h (range
  // tolerance, metres; 0: off) are left out of the prototypes (matching
  // keeps them: leaving them out there moved sub-classes and lost more
  // completeness than it won accuracy). On the development seeds 1-6 of
  // the facade experiment (amn on one thread) the test finds 63 % of the
  // window entities' mixed pixels, 72 % of its flags are mixed pixels,
  // and it raised accuracy 0.469 -> 0.528 for completeness 0.488 -> 0.463.
  double mixed_pixel_tolerance = 0.03;
  double mixed_pixel_beams = 1.6;  // Neighbourhood of the test, in beam spacings (> 0).
  // With a viewpoint, the merged points of a sub-class that lie in the
  // scan's free space at most of its members (free_space.h: placed at the
  // other members, more of them saw through the point than saw a surface
  // at it) are left out of the prototype; margin 0: off.
  FreeSpaceOptions free_space;
  double prototype_voxel = 0.01;  // Metres: merged points are averaged per voxel.
  // A merged point stays in the prototype when points of at least
  // min(prototype_support, entities in the sub-class - 1) distinct entities lie
  // within support_radius metres of it (itself included): a surface of the
  // kind is seen by many of its entities at one place, while spurious
  // returns (mixed pixels blended across a depth edge, about a third of a
  // window's returns in the facade scans; a stray point of another class)
  // fall at a different place in each. 1 keeps every point (the default:
  // with entity poses still 3-6 cm apart on the facade scans, support 2 / 3
  // raised accuracy to 0.57 but cut completeness to 0.40 / 0.29 on the
  // development seeds).
  int prototype_support = 1;
  double support_radius = 0.03;
  MeshOptions mesh;

  absl::Status Validate() const;  // Names the first bad field.
  // Keys: tolerance, min_points, plane_distance, subclass_threshold, match_voxel,
  // icp_distance, icp_iterations, inlier_distance, refined_starts,
  // fine_distance, passes, fine_rotation, rotation_prior, context_ring, max_context_free,
  // veil_angle, mixed_pixel_tolerance,
  // mixed_pixel_beams, min_inlier_share, refit_share, free_space_margin, free_space_beams,
  // prototype_voxel, prototype_support,
  // support_radius, mesh_cell, mesh_sigma, iso_fraction. Unknown keys and bad values are
  // INVALID_ARGUMENT naming the key.
  static absl::StatusOr<Options> FromParameters(const std::map<std::string, std::string>& params);
};

struct Entity {
  int id = 0;
  int32_t label = -1;  // Class index.
  int subclass = 0;    // Index into the class's sub-classes (Prototype.subclass).
  std::vector<uint32_t> indices;
  OrientedBox box;
  Eigen::Isometry3f prototype_to_entity = Eigen::Isometry3f::Identity();
  double match_error = 0;   // Rms of the matched points' distances, metres.
  double inlier_share = 1;  // Of its points on the prototype's reference.
};

struct Prototype {
  int32_t label = -1;
  int subclass = 0;
  int reference = 0;  // Entity id whose frame the prototype is in.
  std::vector<int> entities;
  cloud::Points points;  // Merged and voxel-averaged, in the reference's place.
  TriangleMesh mesh;
};

struct Result {
  std::vector<Entity> entities;
  std::vector<Prototype> prototypes;
  // The scene completed: every point not in a completed class, then each
  // entity's prototype points at the entity's pose.
  cloud::Points points;
  std::vector<int32_t> labels;            // Class index per completed point.
  std::vector<int32_t> entity;            // Entity id per point; -1 for kept points.
  std::vector<TriangleMesh> meshes;       // Per entity (same order): the placed prototype mesh.
  std::map<std::string, double> seconds;  // Stage -> wall seconds.
};

// `labels`: a class index per point (-1: none); `classes`: the class
// indices to complete. INVALID_ARGUMENT for a label count that differs from
// the points, bad options or no class; CANCELLED when `cancel` fires.
// Classes, sub-classes, lone entities and the placed meshes are processed
// on all cores (core/base/parallel.h), with the same result as one thread.
absl::StatusOr<Result> Complete(const cloud::Points& points, const std::vector<int32_t>& labels,
                                const std::vector<int32_t>& classes, const Options& options,
                                const CancelToken& cancel = {});

}  // namespace percept::completion
