#include "core/tabletop/segmentation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include <pcl/ModelCoefficients.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/extract_polygonal_prism_data.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/convex_hull.h>

#include "absl/strings/str_cat.h"
#include "core/tabletop/amplitude.h"
#include "core/tabletop/components.h"
#include "core/tabletop/flying_pixels.h"
#include "core/tabletop/low_confidence.h"

namespace percept::tabletop {
namespace {

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;
constexpr double kDegree = M_PI / 180.0;

struct Plane {
  Eigen::Vector3f normal;
  float d = 0;
  std::vector<uint32_t> inliers;  // Positions in the finite cloud.
  double viewpoint_distance = 0;
};

// The finite points as a PCL cloud and their cloud indices.
struct FinitePoints {
  PclCloud::Ptr pcl{new PclCloud};
  std::vector<uint32_t> index;  // Finite position -> cloud index.
};

// The finite points that are not flying pixels.
FinitePoints MakeFinite(const cloud::PointCloud& cloud, const cloud::Points& points,
                        double flying_pixel_jump) {
  FinitePoints f;
  f.index = cloud::FiniteIndices(points);
  if (flying_pixel_jump > 0 && cloud.organized()) {
    const Eigen::Vector3f origin = cloud.sensor_origin.translation().cast<float>();
    const auto flying = FlyingPixels(points, cloud.width, cloud.height, origin, flying_pixel_jump);
    f.index.erase(
        std::remove_if(f.index.begin(), f.index.end(), [&](uint32_t i) { return flying[i] != 0; }),
        f.index.end());
  }
  f.pcl->resize(f.index.size());
  for (size_t i = 0; i < f.index.size(); ++i) {
    const auto& p = points[f.index[i]];
    (*f.pcl)[i] = pcl::PointXYZ(p.x(), p.y(), p.z());
  }
  return f;
}

// One RANSAC plane on `sample` (positions in f), or nullopt.
std::optional<Plane> FitPlane(const FinitePoints& f, const pcl::Indices& sample,
                              const SegmentationOptions& o) {
  if (sample.size() < 3) return std::nullopt;
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setOptimizeCoefficients(true);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(o.plane_distance);
  sac.setMaxIterations(200);
  if (o.up.squaredNorm() > 0) {
    sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
    sac.setAxis(o.up.normalized());
    sac.setEpsAngle(o.max_tilt_deg * kDegree);
  } else {
    sac.setModelType(pcl::SACMODEL_PLANE);
  }
  sac.setInputCloud(f.pcl);
  pcl::IndicesPtr indices(new pcl::Indices(sample));
  sac.setIndices(indices);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  if (inliers.indices.size() < 3 || coefficients.values.size() != 4) return std::nullopt;
  Plane plane;
  plane.normal =
      Eigen::Vector3f(coefficients.values[0], coefficients.values[1], coefficients.values[2]);
  const float norm = plane.normal.norm();
  if (!(norm > 0)) return std::nullopt;
  plane.normal /= norm;
  plane.d = coefficients.values[3] / norm;
  return plane;
}

void CountInliers(const FinitePoints& f, const Eigen::Vector3f& viewpoint, double distance,
                  Plane* plane) {
  plane->inliers.clear();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < f.pcl->size(); ++i) {
    const Eigen::Vector3f p = (*f.pcl)[i].getVector3fMap();
    if (std::abs(plane->normal.dot(p) + plane->d) < distance) {
      plane->inliers.push_back(static_cast<uint32_t>(i));
      centroid += p.cast<double>();
    }
  }
  if (plane->normal.dot(viewpoint) + plane->d < 0) {
    plane->normal = -plane->normal;
    plane->d = -plane->d;
  }
  if (!plane->inliers.empty()) {
    centroid /= static_cast<double>(plane->inliers.size());
    plane->viewpoint_distance = (centroid - viewpoint.cast<double>()).norm();
  }
}

// Up to max_planes planes, each fitted on the sample minus earlier inliers.
std::vector<Plane> DetectPlanes(const FinitePoints& f, const Eigen::Vector3f& viewpoint,
                                const SegmentationOptions& o) {
  const size_t stride = std::max<size_t>(1, f.pcl->size() / std::max(1, o.ransac_points));
  pcl::Indices sample;
  for (size_t i = 0; i < f.pcl->size(); i += stride) sample.push_back(static_cast<int>(i));
  std::vector<Plane> planes;
  for (int k = 0; k < o.max_planes; ++k) {
    auto plane = FitPlane(f, sample, o);
    if (!plane) break;
    CountInliers(f, viewpoint, o.plane_distance, &*plane);
    if (static_cast<int>(plane->inliers.size()) < o.min_table_points) break;
    pcl::Indices rest;
    for (int i : sample) {
      const Eigen::Vector3f p = (*f.pcl)[i].getVector3fMap();
      if (std::abs(plane->normal.dot(p) + plane->d) >= o.plane_distance) rest.push_back(i);
    }
    sample.swap(rest);
    planes.push_back(std::move(*plane));
  }
  return planes;
}

const Plane* ChooseTable(const std::vector<Plane>& planes, double min_share) {
  size_t largest = 0;
  for (const auto& p : planes) largest = std::max(largest, p.inliers.size());
  const Plane* best = nullptr;
  for (const auto& p : planes) {
    if (static_cast<double>(p.inliers.size()) < min_share * static_cast<double>(largest)) continue;
    if (best == nullptr || p.viewpoint_distance < best->viewpoint_distance) best = &p;
  }
  return best;
}

// Exact Euclidean clusters of `positions` (in f) by PCL.
std::vector<std::vector<uint32_t>> ExactClusters(const PclCloud::Ptr& cloud,
                                                 const std::vector<uint32_t>& positions,
                                                 double tolerance, int min_size) {
  std::vector<std::vector<uint32_t>> out;
  if (positions.empty()) return out;
  pcl::IndicesPtr indices(new pcl::Indices(positions.begin(), positions.end()));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>(false));
  tree->setInputCloud(cloud, indices);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tolerance);
  ec.setMinClusterSize(min_size);
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  ec.setIndices(indices);
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  for (const auto& c : clusters) out.emplace_back(c.indices.begin(), c.indices.end());
  return out;
}

// Euclidean clusters of `positions` (in f), largest first. Dense sets are
// clustered on the centroids of voxels of tolerance / 2 (PCL's radius
// searches would return hundreds of neighbours per point), every point
// following its voxel; clusters outside [min_size, max_size] are dropped.
std::vector<std::vector<uint32_t>> Clusters(const FinitePoints& f,
                                            const std::vector<uint32_t>& positions,
                                            double tolerance, int min_size, int max_size) {
  std::vector<std::vector<uint32_t>> clusters;
  if (positions.size() <= 3000) {
    clusters = ExactClusters(f.pcl, positions, tolerance, 1);
  } else {
    const double voxel = tolerance / 2;
    std::unordered_map<uint64_t, uint32_t> slot;
    std::vector<std::vector<uint32_t>> members;
    PclCloud::Ptr centroids(new PclCloud);
    for (uint32_t i : positions) {
      const Eigen::Vector3f p = (*f.pcl)[i].getVector3fMap();
      const Eigen::Array3i c = (p.array() / voxel).floor().cast<int>();
      const uint64_t key = (static_cast<uint64_t>(c.x() & 0x1fffff) << 42) |
                           (static_cast<uint64_t>(c.y() & 0x1fffff) << 21) |
                           static_cast<uint64_t>(c.z() & 0x1fffff);
      auto [it, added] = slot.emplace(key, static_cast<uint32_t>(members.size()));
      if (added) members.emplace_back();
      members[it->second].push_back(i);
    }
    centroids->resize(members.size());
    for (size_t v = 0; v < members.size(); ++v) {
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (uint32_t i : members[v]) sum += (*f.pcl)[i].getVector3fMap();
      (*centroids)[v].getVector3fMap() = sum / static_cast<float>(members[v].size());
    }
    std::vector<uint32_t> all(members.size());
    std::iota(all.begin(), all.end(), 0u);
    for (const auto& voxels : ExactClusters(centroids, all, tolerance, 1)) {
      clusters.emplace_back();
      for (uint32_t v : voxels) {
        clusters.back().insert(clusters.back().end(), members[v].begin(), members[v].end());
      }
    }
  }
  std::vector<std::vector<uint32_t>> kept;
  for (auto& c : clusters) {
    const int n = static_cast<int>(c.size());
    if (n >= min_size && n <= max_size) kept.push_back(std::move(c));
  }
  std::sort(kept.begin(), kept.end(),
            [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return kept;
}

// The largest connected part of the plane's inliers: the table T.
std::vector<uint32_t> LargestPart(const FinitePoints& f, const std::vector<uint32_t>& inliers,
                                  const SegmentationOptions& o) {
  auto parts = Clusters(f, inliers, o.cluster_tolerance, 1, std::numeric_limits<int>::max());
  if (parts.empty()) return {};
  std::sort(parts.front().begin(), parts.front().end());
  return parts.front();
}

PclCloud::Ptr ConvexHull(const FinitePoints& f, const std::vector<uint32_t>& table,
                         const Eigen::Vector3f& n, float d) {
  PclCloud::Ptr projected(new PclCloud);
  projected->resize(table.size());
  for (size_t i = 0; i < table.size(); ++i) {
    const Eigen::Vector3f p = (*f.pcl)[table[i]].getVector3fMap();
    (*projected)[i].getVector3fMap() = p - (n.dot(p) + d) * n;
  }
  PclCloud::Ptr hull(new PclCloud);
  pcl::ConvexHull<pcl::PointXYZ> chull;
  chull.setDimension(2);
  chull.setInputCloud(projected);
  chull.reconstruct(*hull);
  return hull;
}

// Positions in f inside the prism over the hull, minus the table.
std::vector<uint32_t> PrismPoints(const FinitePoints& f, const PclCloud::Ptr& hull,
                                  const Eigen::Vector3f& viewpoint,
                                  const std::vector<char>& in_table, const SegmentationOptions& o) {
  pcl::ExtractPolygonalPrismData<pcl::PointXYZ> prism;
  prism.setInputCloud(f.pcl);
  prism.setInputPlanarHull(hull);
  prism.setHeightLimits(o.min_height, o.max_height);
  prism.setViewPoint(viewpoint.x(), viewpoint.y(), viewpoint.z());
  pcl::PointIndices inside;
  prism.segment(inside);
  std::vector<uint32_t> out;
  for (int i : inside.indices) {
    if (!in_table[i]) out.push_back(static_cast<uint32_t>(i));
  }
  return out;
}

// Connected components of one role inside a cluster.
void AddComponents(const FinitePoints& f, const std::vector<uint32_t>& positions, PointRole role,
                   const SegmentationOptions& o, ObjectCandidate* object) {
  for (const auto& part :
       Clusters(f, positions, o.cluster_tolerance, o.min_component_points, o.max_cluster_points)) {
    Component c;
    c.role = role;
    for (uint32_t i : part) c.indices.push_back(f.index[i]);
    std::sort(c.indices.begin(), c.indices.end());
    object->components.push_back(std::move(c));
  }
}

// A candidate from its points (positions in f): components from its
// amplitude regions when `regions` is given (components.h), the points
// they leave (and all without it) as connected points of one role.
ObjectCandidate MakeObject(const FinitePoints& f, const std::vector<uint32_t>& cluster,
                           const std::vector<PointRole>& roles, const SegmentationOptions& o,
                           const RegionImage* regions, const std::vector<uint32_t>& position) {
  ObjectCandidate object;
  for (uint32_t i : cluster) object.indices.push_back(f.index[i]);
  std::sort(object.indices.begin(), object.indices.end());
  std::vector<uint32_t> rest = cluster;
  if (regions != nullptr) {
    std::vector<uint32_t> left;  // Cloud indices.
    PartOptions parts;
    parts.gap = o.cluster_tolerance;
    parts.min_points = o.min_component_points;
    parts.by_region = o.amplitude_components;
    parts.smooth_deg = o.component_smooth_deg;
    object.components = RegionComponents(*regions, object.indices, parts, &left);
    rest.clear();
    for (uint32_t index : left) rest.push_back(position[index]);
  }
  std::vector<uint32_t> by_role[5];
  for (uint32_t i : rest) by_role[static_cast<int>(roles[f.index[i]])].push_back(i);
  for (PointRole role : {PointRole::kOutside, PointRole::kNear, PointRole::kShadow}) {
    AddComponents(f, by_role[static_cast<int>(role)], role, o, &object);
  }
  // Role order (outside, near, shadow), largest first within a role.
  std::stable_sort(object.components.begin(), object.components.end(),
                   [](const Component& a, const Component& b) {
                     if (a.role != b.role) return a.role < b.role;
                     return a.indices.size() > b.indices.size();
                   });
  return object;
}

// Table-plane footprint of a point set: occupied cells of footprint_cell.
class Footprint {
 public:
  Footprint(const Segmentation& seg, double cell) : cell_(cell) {
    u_ = seg.normal.unitOrthogonal();
    v_ = seg.normal.cross(u_);
  }
  uint64_t Cell(const Eigen::Vector3f& p) const {
    const int64_t a = static_cast<int64_t>(std::floor(u_.dot(p) / cell_));
    const int64_t b = static_cast<int64_t>(std::floor(v_.dot(p) / cell_));
    return (static_cast<uint64_t>(a & 0xffffffff) << 32) | static_cast<uint64_t>(b & 0xffffffff);
  }
  // The cells of `indices`, dilated by one cell.
  std::unordered_set<uint64_t> Dilated(const cloud::Points& points,
                                       const std::vector<uint32_t>& indices) const {
    std::unordered_set<uint64_t> cells;
    for (uint32_t i : indices) {
      const Eigen::Vector3f& p = points[i];
      for (int du = -1; du <= 1; ++du) {
        for (int dv = -1; dv <= 1; ++dv) {
          cells.insert(Cell(p + static_cast<float>(cell_) * (du * u_ + dv * v_)));
        }
      }
    }
    return cells;
  }

 private:
  double cell_;
  Eigen::Vector3f u_, v_;
};

// Parts of one occluded object fall apart in 3D but share a footprint on
// the table: a candidate whose footprint lies mostly (>= merge_overlap)
// inside a larger candidate's joins it. Candidates are largest first.
void MergeOccludedParts(const cloud::Points& points, const Segmentation& seg,
                        const SegmentationOptions& o, std::vector<std::vector<uint32_t>>* parts) {
  const Footprint footprint(seg, o.footprint_cell);
  for (size_t big = 0; big < parts->size(); ++big) {
    if ((*parts)[big].empty()) continue;
    const auto cells = footprint.Dilated(points, (*parts)[big]);
    for (size_t small = big + 1; small < parts->size(); ++small) {
      auto& s = (*parts)[small];
      if (s.empty()) continue;
      size_t inside = 0;
      for (uint32_t i : s) inside += cells.count(footprint.Cell(points[i]));
      if (static_cast<double>(inside) < o.merge_overlap * static_cast<double>(s.size())) continue;
      (*parts)[big].insert((*parts)[big].end(), s.begin(), s.end());
      s.clear();
    }
  }
  parts->erase(
      std::remove_if(parts->begin(), parts->end(), [](const auto& p) { return p.empty(); }),
      parts->end());
}

// In an organized cloud, two candidates are parts of one object when their
// 3D gap is at most occlusion_max_gap and the image line between their
// nearest pixels crosses only their own pixels, invalid ones and occluders
// (points of another candidate nearer than the farther part, or any point
// nearer than the nearer part; at least one).
class OcclusionTest {
 public:
  OcclusionTest(const cloud::PointCloud& cloud, const cloud::Points& points,
                const std::vector<std::vector<uint32_t>>& parts, double max_gap)
      : width_(cloud.width), points_(points), max_gap_(max_gap), owner_(points.size(), -1) {
    const Eigen::Vector3f origin = cloud.sensor_origin.translation().cast<float>();
    range_.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i) range_[i] = (points[i] - origin).norm();
    for (size_t k = 0; k < parts.size(); ++k) {
      for (uint32_t i : parts[k]) owner_[i] = static_cast<int>(k);
    }
  }

  bool SameObject(const std::vector<uint32_t>& a, int ka, const std::vector<uint32_t>& b,
                  int kb) const {
    const auto [pa, pb] = NearestPixels(a, b);
    if ((points_[pa] - points_[pb]).norm() > max_gap_) return false;
    // Occluders: points of another candidate nearer than the farther end, or
    // any point nearer than the nearer end.
    const float near_limit = std::min(range_[pa], range_[pb]) - 0.01f;
    const float far_limit = std::max(range_[pa], range_[pb]);
    int x0 = static_cast<int>(pa % width_), y0 = static_cast<int>(pa / width_);
    const int x1 = static_cast<int>(pb % width_), y1 = static_cast<int>(pb / width_);
    const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
    const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int err = dx + dy, occluders = 0;
    while (x0 != x1 || y0 != y1) {  // Bresenham's line.
      const size_t i = static_cast<size_t>(y0) * width_ + static_cast<size_t>(x0);
      const bool own = owner_[i] == ka || owner_[i] == kb;
      if (!own && std::isfinite(range_[i])) {
        const float limit = owner_[i] >= 0 ? far_limit : near_limit;
        if (range_[i] >= limit) return false;
        ++occluders;
      }
      const int e2 = 2 * err;
      if (e2 >= dy) err += dy, x0 += sx;
      if (e2 <= dx) err += dx, y0 += sy;
    }
    return occluders > 0;
  }

 private:
  std::pair<uint32_t, uint32_t> NearestPixels(const std::vector<uint32_t>& a,
                                              const std::vector<uint32_t>& b) const {
    const size_t sa = std::max<size_t>(1, a.size() / 400), sb = std::max<size_t>(1, b.size() / 400);
    std::pair<uint32_t, uint32_t> best{a[0], b[0]};
    int64_t best_d = std::numeric_limits<int64_t>::max();
    for (size_t i = 0; i < a.size(); i += sa) {
      const int64_t xa = a[i] % width_, ya = a[i] / width_;
      for (size_t j = 0; j < b.size(); j += sb) {
        const int64_t ddx = xa - b[j] % width_, ddy = ya - b[j] / width_;
        if (ddx * ddx + ddy * ddy < best_d) best_d = ddx * ddx + ddy * ddy, best = {a[i], b[j]};
      }
    }
    return best;
  }

  uint32_t width_;
  const cloud::Points& points_;
  double max_gap_;
  std::vector<int> owner_;
  std::vector<float> range_;
};

void MergeAroundOccluders(const cloud::PointCloud& cloud, const cloud::Points& points,
                          const SegmentationOptions& o, std::vector<std::vector<uint32_t>>* parts) {
  const OcclusionTest test(cloud, points, *parts, o.occlusion_max_gap);
  for (size_t big = 0; big < parts->size(); ++big) {
    for (size_t small = big + 1; small < parts->size(); ++small) {
      auto& s = (*parts)[small];
      if (s.empty() || (*parts)[big].empty()) continue;
      if (!test.SameObject((*parts)[big], static_cast<int>(big), s, static_cast<int>(small)))
        continue;
      (*parts)[big].insert((*parts)[big].end(), s.begin(), s.end());
      s.clear();
    }
  }
  parts->erase(
      std::remove_if(parts->begin(), parts->end(), [](const auto& p) { return p.empty(); }),
      parts->end());
}

// Smallest distance between (up to 400 sampled) points of two sets.
float Gap(const cloud::Points& points, const std::vector<uint32_t>& a,
          const std::vector<uint32_t>& b) {
  const size_t sa = std::max<size_t>(1, a.size() / 400), sb = std::max<size_t>(1, b.size() / 400);
  float best = std::numeric_limits<float>::max();
  for (size_t i = 0; i < a.size(); i += sa) {
    for (size_t j = 0; j < b.size(); j += sb) {
      best = std::min(best, (points[a[i]] - points[b[j]]).squaredNorm());
    }
  }
  return std::sqrt(best);
}

// A fragment (fewer than fragment_share of the points of the nearest larger
// candidate within fragment_gap) joins that candidate: what is left of
// an object's far side or rim after the cuts above. Largest first in and out.
void MergeFragments(const cloud::Points& points, const SegmentationOptions& o,
                    std::vector<std::vector<uint32_t>>* parts) {
  for (size_t small = parts->size(); small-- > 1;) {
    auto& s = (*parts)[small];
    int into = -1;
    float nearest = static_cast<float>(o.fragment_gap);
    for (size_t big = 0; big < small; ++big) {
      const auto& b = (*parts)[big];
      if (static_cast<double>(s.size()) >= o.fragment_share * static_cast<double>(b.size()))
        continue;
      const float gap = Gap(points, s, b);
      if (gap <= nearest) nearest = gap, into = static_cast<int>(big);
    }
    if (into < 0) continue;
    (*parts)[into].insert((*parts)[into].end(), s.begin(), s.end());
    s.clear();
  }
  parts->erase(
      std::remove_if(parts->begin(), parts->end(), [](const auto& p) { return p.empty(); }),
      parts->end());
}

absl::Status Cancelled() { return absl::CancelledError("segmentation cancelled"); }

}  // namespace

const char* RoleName(PointRole role) {
  switch (role) {
    case PointRole::kTable:
      return "table";
    case PointRole::kOutside:
      return "outside";
    case PointRole::kNear:
      return "near";
    case PointRole::kShadow:
      return "shadow";
    default:
      return "other";
  }
}

absl::Status SegmentationOptions::Validate() const {
  if (!(plane_distance > 0)) return absl::InvalidArgumentError("plane_distance: must be > 0");
  if (!(flying_pixel_jump >= 0))
    return absl::InvalidArgumentError("flying_pixel_jump: must be >= 0");
  if (!(max_tilt_deg > 0 && max_tilt_deg < 90))
    return absl::InvalidArgumentError("max_tilt_deg: must be in (0, 90)");
  if (max_planes < 1) return absl::InvalidArgumentError("max_planes: must be >= 1");
  if (!(min_plane_share > 0 && min_plane_share <= 1))
    return absl::InvalidArgumentError("min_plane_share: must be in (0, 1]");
  if (min_table_points < 3) return absl::InvalidArgumentError("min_table_points: must be >= 3");
  if (ransac_points < 100) return absl::InvalidArgumentError("ransac_points: must be >= 100");
  if (!(min_height < near_height && near_height < max_height))
    return absl::InvalidArgumentError("near_height: needs min_height < near_height < max_height");
  if (shadow_max_points < 1) return absl::InvalidArgumentError("shadow_max_points: must be >= 1");
  if (!(merge_normal_deg > 0)) return absl::InvalidArgumentError("merge_normal_deg: must be > 0");
  if (!(cluster_tolerance > 0)) return absl::InvalidArgumentError("cluster_tolerance: must be > 0");
  if (min_cluster_points < 1 || max_cluster_points < min_cluster_points)
    return absl::InvalidArgumentError("min_cluster_points: needs 1 <= min <= max_cluster_points");
  if (!(low_confidence_share >= 0 && low_confidence_share <= 1))
    return absl::InvalidArgumentError("low_confidence_share: must be in [0, 1]");
  if (!(low_confidence_depth >= 0))
    return absl::InvalidArgumentError("low_confidence_depth: must be >= 0");
  if (min_component_points < 1)
    return absl::InvalidArgumentError("min_component_points: must be >= 1");
  if (!(component_smooth_deg >= 0 && component_smooth_deg < 90))
    return absl::InvalidArgumentError("component_smooth_deg: must be in [0, 90)");
  return absl::OkStatus();
}

absl::StatusOr<Segmentation> Segment(const cloud::PointCloud& cloud, const SegmentationOptions& o,
                                     const CancelToken& cancel) {
  if (auto s = o.Validate(); !s.ok()) return s;
  auto points = cloud::ReadPoints(cloud);
  if (!points.ok()) return points.status();
  Segmentation seg;
  seg.roles.assign(cloud.size(), PointRole::kOther);
  const FinitePoints f = MakeFinite(cloud, *points, o.flying_pixel_jump);
  const Eigen::Vector3f viewpoint = cloud.sensor_origin.translation().cast<float>();
  const std::vector<Plane> planes = DetectPlanes(f, viewpoint, o);
  const Plane* table = ChooseTable(planes, o.min_plane_share);
  if (table == nullptr) return seg;
  if (cancel.Cancelled()) return Cancelled();

  std::vector<uint32_t> t = LargestPart(f, table->inliers, o);
  if (static_cast<int>(t.size()) < o.min_table_points) return seg;
  seg.table_found = true;
  seg.normal = table->normal;
  seg.d = table->d;
  std::vector<char> in_table(f.pcl->size(), 0);
  for (uint32_t i : t) in_table[i] = 1;
  const PclCloud::Ptr hull = ConvexHull(f, t, seg.normal, seg.d);
  for (const auto& p : *hull) seg.hull.push_back(p.getVector3fMap());
  if (cancel.Cancelled()) return Cancelled();

  std::vector<uint32_t> candidates = PrismPoints(f, hull, viewpoint, in_table, o);
  for (uint32_t i : t) seg.roles[f.index[i]] = PointRole::kTable;
  for (uint32_t i : candidates) {
    seg.roles[f.index[i]] =
        seg.Height((*points)[f.index[i]]) < o.near_height ? PointRole::kNear : PointRole::kOutside;
  }
  if (o.use_amplitude && cloud.organized() && cloud.HasField("amplitude")) {
    auto amplitude = cloud::ReadFloatField(cloud, "amplitude");
    if (!amplitude.ok()) return amplitude.status();
    if (o.range_compensated_amplitude) {
      // a * r^2: the 1/r^2 fall-off of the modulated light removed, so that
      // the table's amplitude statistics describe its reflectance rather
      // than its distance (the SR-4000's own "convert to gray" mode).
      for (size_t i = 0; i < amplitude->size(); ++i) {
        (*amplitude)[i] *= ((*points)[i] - viewpoint).squaredNorm();
      }
    }
    const bool parts = o.amplitude_components || o.component_smooth_deg > 0;
    AmplitudeInput in{cloud.width, cloud.height, &*amplitude,
                      &*points,    &seg,         parts ? &seg.amplitude_region : nullptr};
    seg.amplitude = GrowAmplitudeRegions(in, o);
  }
  if (cancel.Cancelled()) return Cancelled();

  std::vector<std::vector<uint32_t>> low_regions;  // Cloud indices.
  std::vector<char> in_low(cloud.size(), 0);
  if (o.use_amplitude && o.low_confidence_share > 0 && cloud.organized() &&
      cloud.HasField("confidence")) {
    auto confidence = cloud::ReadFloatField(cloud, "confidence");
    if (!confidence.ok()) return confidence.status();
    std::vector<char> usable(cloud.size(), 0);
    for (uint32_t i : f.index) usable[i] = 1;
    const LowConfidenceInput in{cloud.width, cloud.height, &*confidence, &*points,
                                &usable,     &seg,         viewpoint};
    low_regions = LowConfidenceRegions(in, o);
    for (const auto& region : low_regions) {
      for (uint32_t i : region) {
        in_low[i] = 1;
        PointRole& r = seg.roles[i];
        if (r == PointRole::kTable || r == PointRole::kOther) {
          r = std::abs(seg.Height((*points)[i])) < o.near_height ? PointRole::kNear
                                                                 : PointRole::kOutside;
        }
      }
    }
  }

  std::vector<uint32_t> object_points;
  for (size_t i = 0; i < f.index.size(); ++i) {
    const PointRole r = seg.roles[f.index[i]];
    if (in_low[f.index[i]]) continue;
    if (r == PointRole::kOutside || r == PointRole::kNear || r == PointRole::kShadow)
      object_points.push_back(static_cast<uint32_t>(i));
  }
  std::vector<char> clustered(cloud.size(), 0);
  auto clusters =
      Clusters(f, object_points, o.cluster_tolerance, o.min_cluster_points, o.max_cluster_points);
  for (auto& c : clusters) {
    for (uint32_t& i : c) i = f.index[i];
  }
  // Low-confidence regions take the clusters inside their outline and then
  // stay out of the 3D merges: their points' positions are not their
  // objects' (displaced below the table, noisy), so no 3D test applies.
  AttachLowConfidenceRegions(cloud.width, cloud.height, &low_regions, &clusters);
  if (o.merge_overlap <= 1) MergeOccludedParts(*points, seg, o, &clusters);
  if (cloud.organized() && o.occlusion_max_gap > 0) {
    MergeAroundOccluders(cloud, *points, o, &clusters);
  }
  if (o.fragment_share > 0) MergeFragments(*points, o, &clusters);
  // Every candidate with where it came from: low-confidence regions carry
  // their ray height (NaN without low_confidence_ray_height).
  struct Candidate {
    std::vector<uint32_t> indices;  // Cloud indices, then positions in f.
    bool low_confidence = false;
    float ray_height = std::numeric_limits<float>::quiet_NaN();
  };
  std::vector<Candidate> found;
  for (auto& cluster : clusters)
    found.push_back({std::move(cluster), false, std::numeric_limits<float>::quiet_NaN()});
  for (auto& region : low_regions) {
    if (region.empty()) continue;
    const float height = o.low_confidence_ray_height ? RayHeight(*points, region, seg, viewpoint)
                                                     : std::numeric_limits<float>::quiet_NaN();
    found.push_back({std::move(region), true, height});
  }
  std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) {
    return a.indices.size() > b.indices.size();
  });
  std::vector<uint32_t> position(cloud.size(), 0);
  for (size_t i = 0; i < f.index.size(); ++i) position[f.index[i]] = static_cast<uint32_t>(i);
  const RegionImage region_image{cloud.width, cloud.height, &*points, &seg.roles,
                                 &seg.amplitude_region};
  const RegionImage* regions = seg.amplitude_region.empty() ? nullptr : &region_image;
  for (Candidate& c : found) {
    for (uint32_t& i : c.indices) i = position[i];
    seg.objects.push_back(MakeObject(f, c.indices, seg.roles, o, regions, position));
    seg.objects.back().ray_height = c.ray_height;
    seg.objects.back().low_confidence_region = c.low_confidence;
    for (uint32_t i : seg.objects.back().indices) clustered[i] = 1;
  }
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!clustered[i] && seg.roles[i] != PointRole::kTable) seg.roles[i] = PointRole::kOther;
  }
  for (size_t i = 0; i < f.index.size(); ++i) {
    if (seg.roles[f.index[i]] == PointRole::kTable) seg.table_indices.push_back(f.index[i]);
  }
  return seg;
}

}  // namespace percept::tabletop
