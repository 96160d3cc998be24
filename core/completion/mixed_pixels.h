// Mixed pixels of a scan from one viewpoint: a beam that straddles a depth
// edge returns a range blended between the two surfaces, a point in the
// air between them (in the facade scans about 30 % of a window's returns:
// the niche behind the frame is 0.6 m deep). Such points are no surface of
// the object; merged into a prototype they become blobs in the air of
// every completed entity (the mesh of one scattered point has the area of
// a sphere of the shell's radius), and they lie in a different place in
// every view, so they also pull ICP off.
//
// Test, per point p at range r from the viewpoint along direction u: the
// points whose directions lie within `angular_radius` of u (its
// neighbouring beams: within `beams` times the median angle between
// neighbouring beams; 1.6: the 8 beams around on a regular scan grid)
// are searched; p is a mixed pixel when some of them are nearer than
// r - tolerance and some farther than r + tolerance (p lies between two
// surfaces along the view) while none is within tolerance of r (no
// surface continues at p's range). A true surface point at a depth edge
// has neighbours on its own surface (the next beam along the edge, or the
// next along an oblique reveal or sill); a mixed pixel's range is a random
// blend, so its neighbours lie on the two surfaces it blends or at other
// blends. tolerance should be about three times the range noise sigma
// (3 cm for the 1 cm of an LMS200).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/cloud/point_cloud.h"

namespace percept::completion {

struct MixedPixelOptions {
  double tolerance = 0.03;  // Metres.
  // The neighbourhood, in median angles between neighbouring beams.
  double beams = 1.6;
};

// One flag per point of `points`: true for a mixed pixel. Only the points
// with `tested[i]` true are tested (all points serve as neighbours);
// `tested` empty: every point. Non-finite points are never flagged.
std::vector<bool> MixedPixels(const cloud::Points& points, const Eigen::Vector3f& viewpoint,
                              const std::vector<bool>& tested, const MixedPixelOptions& options);

}  // namespace percept::completion
