// Object candidates from low-confidence pixels of an organized TOF image
// (bln paper, sections V and VI-A), used by Segment(). Internal to
// core/tabletop.
//
// A TOF camera sees little of a glass: its light passes through, comes back
// weakly from the glass surface or from the support behind it (ranges
// displaced below the table, "showing no geometry information at all",
// Fig. 4), and the sensor grades those returns with low confidence; shiny
// metal (silverware) gets low or zero confidence too. In 3D such points are
// too sparse and scattered to cluster, but in the image they form a compact
// patch on the table. A pixel is low-confidence when its confidence is
// below a share of the table's median; the table's image area is where the
// pixel's ray crosses the table plane inside the table's convex hull; such
// pixels from max_height above down to a depth below the plane, connected
// in the image across gaps of one pixel (the returns that passed the glass
// and hit the table), are a region.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/cloud/point_cloud.h"
#include "core/tabletop/segmentation.h"

namespace percept::tabletop {

struct LowConfidenceInput {
  uint32_t width = 0, height = 0;                  // The organized image.
  const std::vector<float>* confidence = nullptr;  // One per pixel.
  const cloud::Points* points = nullptr;           // One per pixel (NaN: invalid).
  const std::vector<char>* usable = nullptr;       // One per pixel: finite, not a flying pixel.
  const Segmentation* seg = nullptr;               // Plane, hull and T (roles) in.
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();
};

// The low-confidence regions (cloud indices, sorted) of at least
// min_cluster_points pixels; none when low_confidence_share is 0 or T has
// no positive confidence.
std::vector<std::vector<uint32_t>> LowConfidenceRegions(const LowConfidenceInput& in,
                                                        const SegmentationOptions& options);

// 3D clusters (cloud indices) no larger than a region that lie mostly
// (>= half their pixels) inside its convex outline in the image join that
// region (e.g. the opaque contents of a glass) and leave `clusters`.
void AttachLowConfidenceRegions(uint32_t width, uint32_t height,
                                std::vector<std::vector<uint32_t>>* regions,
                                std::vector<std::vector<uint32_t>>* clusters);

// The height of a low-confidence region's object read from its rays rather
// than its points (section V: the points of glasses and bottles "will be
// estimated and sampled somewhere else in space", but the pixels they fill
// are the object's silhouette). The foot is the 10th percentile, nearest the
// sensor, of the rays' table crossings; the object's width is the 5-95th
// percentile spread of the rays across the view in the upright plane through
// the foot; each ray is cut with the upright plane half that width behind the
// foot (the axis of a round object: the back rim that tops a glass's
// silhouette seen from above is then counted half its depth too high rather
// than its whole depth), and the height is the 98th percentile of the cuts'
// heights above the table (>= 0; high enough to keep a bottle's neck). NaN
// when fewer than 3 rays go down to the table. On the validation scenes
// against the front plane and the 90th percentile: glass median 0.146 ->
// 0.128 m, low-confidence bottles 0.186 -> 0.192 m (true 0.09-0.15 and
// 0.22-0.32), full model 237 -> 240 of 287 candidates, 171 -> 173 of 195
// objects.
float RayHeight(const cloud::Points& points, const std::vector<uint32_t>& region,
                const Segmentation& seg, const Eigen::Vector3f& viewpoint);

}  // namespace percept::tabletop
