// Free space of a scan from one viewpoint, for cleaning the merged points
// of a prototype (beyond the amn paper, whose section 3.3 meshes the merged
// cloud as it is). A prototype merges the registered members of a
// sub-class, so each of its points can be placed back at every member: at
// member B's place, B's beams either end near the point (B saw a surface
// there), pass it and end farther along (B saw through it: the point is in
// free space there), or end before it or do not reach it (no evidence: B
// is occluded there, or out of the scan). A surface of the kind is seen at
// its place by the members that see that part; a mixed pixel (a range
// blended across a depth edge, in the air of a window's niche), a stray
// point of another class or a point beyond the kind's extent lies where
// most members saw through. PrototypeInFreeSpace flags the points that
// more members saw through than saw a surface at.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "core/cloud/point_cloud.h"

namespace percept::completion {

struct FreeSpaceOptions {
  // Metres: a scan point within margin of a place (or a beam near its
  // direction that ends within margin of its range) is a surface there, a
  // beam that ends more than margin beyond it saw through it. Larger than
  // the members' pose errors (a few centimetres on the facade scans), or
  // a surface seen at a shifted member reads as free space. Development
  // seeds 1-6 of the facade experiment (amn on one thread; off / 0.03 /
  // 0.05 / 0.08): completeness 0.572 / 0.511 / 0.543 / 0.558, accuracy
  // 0.554 / 0.604 / 0.596 / 0.584: the glass
  // (30 % of its beams return) and the 6 cm frame bars at members a few
  // centimetres off read as free space at smaller margins.
  double margin = 0.08;
  // The beams near a direction: within `beams` times the scan's median
  // angle between neighbouring beams (1.6: the 8 around, as mixed_pixels.h).
  double beams = 1.6;
  // A place is seen through when more than this share of the beams near
  // its direction end beyond it, in [0, 1).
  double through_share = 0.5;
};

enum class Evidence { kNone, kSurface, kThrough };

class FreeSpace {
 public:
  // `scan`: every return of the scan (non-finite ones are skipped), in the
  // frame of `viewpoint`; the returns with `unreliable[i]` set (mixed
  // pixels: their range says neither where a surface is nor how far the
  // beam went) are skipped too (empty: none).
  FreeSpace(const cloud::Points& scan, const Eigen::Vector3f& viewpoint,
            const FreeSpaceOptions& options, const std::vector<bool>& unreliable = {});
  ~FreeSpace();
  FreeSpace(FreeSpace&&) noexcept;

  // kSurface when a return lies within margin of `p` or a beam near its
  // direction ends within margin of its range; else kThrough when
  // more than half of the beams near p's direction end beyond p by more
  // than margin; else (those beams end before p, or there are none) kNone.
  // Safe to call concurrently.
  Evidence At(const Eigen::Vector3f& p) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Per merged point (`points`, in the prototype's frame; `source[i]`: the
// index into `placements` of the member it came from), whether it lies in
// free space: placed at every other member (`placements`: prototype ->
// scan frame, one per member), more of them saw through it than saw a
// surface at it. Points are tested on all cores (parallel.h).
std::vector<bool> PrototypeInFreeSpace(const FreeSpace& space, const cloud::Points& points,
                                       const std::vector<int>& source,
                                       const std::vector<Eigen::Isometry3f>& placements);

}  // namespace percept::completion
