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
// are the object's silhouette): each pixel's ray is cut with the upright
// plane facing the sensor through the region's foot (the 10th percentile,
// nearest the sensor, of the rays' table crossings), and the height is the
// 90th percentile of the cuts' heights above the table (>= 0). NaN when
// fewer than 3 rays go down to the table.
float RayHeight(const cloud::Points& points, const std::vector<uint32_t>& region,
                const Segmentation& seg, const Eigen::Vector3f& viewpoint);

}  // namespace percept::tabletop
