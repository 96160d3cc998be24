// Hole filling by linear interpolation: the baseline the amn paper's
// section 4 compares occlusion completion against (its reference [6]).
// The points of one roughly planar entity (a window seen through a tree)
// are expressed in their principal axes (the two largest span the plane,
// the third is depth) and binned on a square grid of `cell` metres over
// their extent in the plane. Every empty cell that lies between two
// occupied cells of its row gets the depth interpolated linearly between
// them, likewise along its column; where both apply the two are averaged.
// Cells outside the hull of what was seen stay empty: interpolation only
// bridges holes, it never extrapolates. Choose `cell` at about twice the
// point spacing: finer cells leave empty cells between neighbouring points
// that the interpolation then "fills" all over the surface.
#pragma once

#include "core/cloud/point_cloud.h"

namespace percept::completion {

// The observed points followed by one point per filled cell (at the cell's
// centre in the plane, the interpolated depth). Fewer than 3 points, or a
// cell <= 0, return the points unchanged. O(points + cells).
cloud::Points FillHolesLinearly(const cloud::Points& points, double cell);

}  // namespace percept::completion
