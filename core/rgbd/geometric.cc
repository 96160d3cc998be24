#include "core/rgbd/geometric.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <limits>
#include <unordered_map>
#include <utility>

#include <pcl/features/integral_image_normal.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"

namespace percept::rgbd {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Clock = std::chrono::steady_clock;

// Seconds since `t`; restarts `t`.
double Lap(Clock::time_point& t) {
  const auto now = Clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

double Rad(double deg) { return deg * M_PI / 180.0; }

// Voxel keys packed into 64 bits (21 bits a coordinate: +-20 km at 2 cm).
uint64_t Pack(const Eigen::Vector3i& k) {
  constexpr int64_t kOffset = int64_t{1} << 20;
  auto c = [](int v) { return static_cast<uint64_t>((v + kOffset) & 0x1fffff); };
  return (c(k.x()) << 42) | (c(k.y()) << 21) | c(k.z());
}

Eigen::Vector3i KeyOf(const Eigen::Vector3f& p, double leaf) {
  return (p.cast<double>() / leaf).array().floor().cast<int>();
}

struct VoxelGrid {
  Cloud::Ptr centroids;
  std::vector<Eigen::Vector3i> keys;  // Per voxel.
  absl::flat_hash_map<uint64_t, int> index;
};

// Voxel centroids of the world points of every pixel with depth; pixel_voxel[i] = voxel or -1.
VoxelGrid Voxelize(const std::vector<Eigen::Vector3f>& world, double leaf,
                   std::vector<int>* pixel_voxel) {
  VoxelGrid g;
  std::vector<Eigen::Vector4d> sums;
  pixel_voxel->assign(world.size(), -1);
  g.index.reserve(world.size() / 8);
  for (size_t i = 0; i < world.size(); ++i) {
    if (!world[i].allFinite()) continue;
    const Eigen::Vector3i key = KeyOf(world[i], leaf);
    auto [it, added] = g.index.try_emplace(Pack(key), static_cast<int>(sums.size()));
    if (added) {
      sums.emplace_back(Eigen::Vector4d::Zero());
      g.keys.push_back(key);
    }
    sums[it->second] += Eigen::Vector4d(world[i].x(), world[i].y(), world[i].z(), 1);
    (*pixel_voxel)[i] = it->second;
  }
  g.centroids = std::make_shared<Cloud>();
  g.centroids->resize(sums.size());
  for (size_t v = 0; v < sums.size(); ++v) {
    const Eigen::Vector3d c = sums[v].head<3>() / sums[v].w();
    (*g.centroids)[v].getVector3fMap() = c.cast<float>();
  }
  return g;
}

// Statistical outlier removal (as PCL's StatisticalOutlierRemoval: mean
// distance to the k nearest other voxels, kept when within mean + stddev_mult
// * stddev of all), the k nearest found exactly in the grid: rings of cells
// around the voxel's cell until the k-th distance is inside the searched
// block; the few voxels still unresolved after 3 rings use a k-d tree.
pcl::Indices KeptVoxels(const VoxelGrid& g, double leaf, int k, double stddev_mult) {
  const Cloud& c = *g.centroids;
  const int n = static_cast<int>(c.size());
  std::vector<float> mean_distance(n, 0.f);
  std::vector<int> unresolved;
  std::vector<float> d2;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f p = c[i].getVector3fMap();
    const Eigen::Vector3i& key = g.keys[i];
    // Distance from p to the faces of its own cell.
    const Eigen::Vector3f lo = key.cast<float>() * static_cast<float>(leaf);
    const Eigen::Vector3f frac = p - lo;
    const float margin = std::min(frac.minCoeff(), static_cast<float>(leaf) - frac.maxCoeff());
    d2.clear();
    bool exact = false;
    float kth = std::numeric_limits<float>::infinity();  // k-th smallest d2 found so far.
    // Smallest distance from p to a cell `d` cells away along one axis.
    auto gap = [&](int d, float f) {
      if (d == 0) return 0.f;
      const float lf = static_cast<float>(leaf);
      return (std::abs(d) - 1) * lf + (d > 0 ? lf - f : f);
    };
    for (int r = 1; r <= 3 && !exact; ++r) {
      for (int dz = -r; dz <= r; ++dz) {
        const float gz = gap(dz, frac.z());
        for (int dy = -r; dy <= r; ++dy) {
          const float gy = gap(dy, frac.y());
          for (int dx = -r; dx <= r; ++dx) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;  // Shell.
            const float gx = gap(dx, frac.x());
            if (gx * gx + gy * gy + gz * gz >= kth) continue;  // Nothing there can be closer.
            const auto it = g.index.find(Pack(key + Eigen::Vector3i(dx, dy, dz)));
            if (it == g.index.end()) continue;
            d2.push_back((c[it->second].getVector3fMap() - p).squaredNorm());
          }
        }
      }
      if (static_cast<int>(d2.size()) >= k) {
        std::nth_element(d2.begin(), d2.begin() + (k - 1), d2.end());
        kth = d2[k - 1];
        const float bound = static_cast<float>(r * leaf) + std::max(0.f, margin);
        exact = kth <= bound * bound;
      }
    }
    if (!exact) {
      unresolved.push_back(i);
      continue;
    }
    double sum = 0;
    for (int j = 0; j < k; ++j) sum += std::sqrt(d2[j]);
    mean_distance[i] = static_cast<float>(sum / k);
  }
  if (!unresolved.empty()) {
    pcl::search::KdTree<pcl::PointXYZ> tree(false);
    tree.setInputCloud(g.centroids);
    pcl::Indices nearest;
    std::vector<float> distance;
    for (int i : unresolved) {
      const int found = tree.nearestKSearch(c[i], k + 1, nearest, distance);
      double sum = 0;
      for (int j = 1; j < found; ++j) sum += std::sqrt(distance[j]);
      mean_distance[i] = static_cast<float>(found > 1 ? sum / (found - 1) : 0.0);
    }
  }
  double sum = 0, sq = 0;
  for (float d : mean_distance) sum += d, sq += static_cast<double>(d) * d;
  const double mean = sum / n;
  const double variance = n > 1 ? (sq - sum * sum / n) / (n - 1) : 0.0;
  const double threshold = mean + stddev_mult * std::sqrt(std::max(variance, 0.0));
  pcl::Indices kept;
  for (int i = 0; i < n; ++i) {
    if (mean_distance[i] <= threshold) kept.push_back(i);
  }
  return kept;
}

// Integral-image normals on every stride-th pixel (camera frame), each
// pixel taking its sample's normal, turned to the world and averaged per voxel.
std::vector<Eigen::Vector3f> VoxelNormals(const Frame& frame, const std::vector<int>& pixel_voxel,
                                          size_t voxels, double smoothing, int stride) {
  const int w = frame.width(), h = frame.height();
  auto organized = std::make_shared<Cloud>();
  organized->width = static_cast<uint32_t>((w + stride - 1) / stride);
  organized->height = static_cast<uint32_t>((h + stride - 1) / stride);
  organized->is_dense = false;
  organized->resize(static_cast<size_t>(organized->width) * organized->height);
  for (uint32_t v = 0; v < organized->height; ++v) {
    const cv::Vec3f* row = frame.points.ptr<cv::Vec3f>(static_cast<int>(v) * stride);
    for (uint32_t u = 0; u < organized->width; ++u) {
      const cv::Vec3f& p = row[u * stride];
      organized->at(u, v).getVector3fMap() = Eigen::Vector3f(p[0], p[1], p[2]);
    }
  }
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(0.03f);
  ne.setNormalSmoothingSize(static_cast<float>(std::max(1.0, smoothing / stride)));
  ne.setInputCloud(organized);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  const Eigen::Matrix3f rotation = frame.camera_to_world.linear().cast<float>();
  std::vector<Eigen::Vector3f> sum(voxels, Eigen::Vector3f::Zero());
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const int voxel = pixel_voxel[static_cast<size_t>(v) * w + u];
      if (voxel < 0) continue;
      const size_t sample = static_cast<size_t>(v / stride) * organized->width + u / stride;
      Eigen::Vector3f n = normals[sample].getNormalVector3fMap();
      if (!n.allFinite()) continue;
      // Towards the camera (the optical centre is the origin of the camera frame).
      if (n.dot((*organized)[sample].getVector3fMap()) > 0) n = -n;
      sum[voxel] += rotation * n;
    }
  }
  for (auto& n : sum) {
    const float norm = n.norm();
    n = norm > 0 ? Eigen::Vector3f(n / norm) : Eigen::Vector3f::Zero();
  }
  return sum;
}

struct Plane {
  Eigen::Vector3f n;
  float d = 0;
  float Distance(const Eigen::Vector3f& p) const { return n.dot(p) + d; }
};

// RANSAC on `indices` of `cloud` with a model constrained by `axis`; false when none.
bool FitPlane(const Cloud::Ptr& cloud, const pcl::Indices& indices, int model,
              const Eigen::Vector3f& axis, double angle_deg, double distance, Plane* plane,
              pcl::Indices* inliers) {
  if (indices.size() < 3) return false;
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(model);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setAxis(axis);
  seg.setEpsAngle(Rad(angle_deg));
  seg.setDistanceThreshold(distance);
  seg.setMaxIterations(300);
  seg.setInputCloud(cloud);
  seg.setIndices(std::make_shared<pcl::Indices>(indices));
  pcl::ModelCoefficients coefficients;
  pcl::PointIndices found;
  seg.segment(found, coefficients);
  if (found.indices.size() < 3 || coefficients.values.size() != 4) return false;
  Eigen::Vector4f c(coefficients.values[0], coefficients.values[1], coefficients.values[2],
                    coefficients.values[3]);
  const float norm = c.head<3>().norm();
  if (!(norm > 0)) return false;
  c /= norm;
  plane->n = c.head<3>();
  plane->d = c[3];
  *inliers = std::move(found.indices);
  return true;
}

// Region growing on a plane: the points of `indices` projected onto the
// plane with unit normal `n` fall into square cells of `cell` metres; the
// 8-connected components of occupied cells are the groups.
std::vector<pcl::Indices> PlaneGroups(const Cloud& cloud, const pcl::Indices& indices,
                                      const Eigen::Vector3f& n, double cell) {
  std::vector<pcl::Indices> groups;
  if (indices.empty()) return groups;
  const Eigen::Vector3f e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  std::vector<Eigen::Vector2i> at(indices.size());
  Eigen::Vector2i lo = Eigen::Vector2i::Constant(std::numeric_limits<int>::max());
  Eigen::Vector2i hi = Eigen::Vector2i::Constant(std::numeric_limits<int>::min());
  for (size_t k = 0; k < indices.size(); ++k) {
    const Eigen::Vector3f p = cloud[indices[k]].getVector3fMap();
    at[k] = Eigen::Vector2i(static_cast<int>(std::floor(p.dot(e1) / cell)),
                            static_cast<int>(std::floor(p.dot(e2) / cell)));
    lo = lo.cwiseMin(at[k]);
    hi = hi.cwiseMax(at[k]);
  }
  const Eigen::Vector2i size = hi - lo + Eigen::Vector2i::Ones();
  if (static_cast<int64_t>(size.x()) * size.y() > (int64_t{64} << 20)) {  // Absurd extent.
    groups.push_back(indices);
    return groups;
  }
  cv::Mat occupied = cv::Mat::zeros(size.y() + 2, size.x() + 2, CV_8U), component;
  for (const auto& c : at) occupied.at<uint8_t>(c.y() - lo.y() + 1, c.x() - lo.x() + 1) = 255;
  const int count = cv::connectedComponents(occupied, component, 8, CV_32S);
  groups.resize(count > 0 ? count - 1 : 0);
  for (size_t k = 0; k < indices.size(); ++k) {
    const int id = component.at<int>(at[k].y() - lo.y() + 1, at[k].x() - lo.x() + 1);
    groups[id - 1].push_back(indices[k]);
  }
  return groups;
}

// Segments of one object group: horizontal planes from the highest down,
// the points above each grouped separately (section IV-B).
std::vector<pcl::Indices> SplitOnSupports(const Cloud::Ptr& voxels, const pcl::Indices& group,
                                          const Plane& ground, const GeometricOptions& o) {
  std::vector<float> heights;
  pcl::Indices rest = group;
  for (int k = 0; k < 4 && static_cast<int>(rest.size()) >= o.min_plane_voxels; ++k) {
    Plane plane;
    pcl::Indices inliers;
    if (!FitPlane(voxels, rest, pcl::SACMODEL_PERPENDICULAR_PLANE, ground.n, o.plane_angle_deg,
                  o.plane_distance, &plane, &inliers) ||
        static_cast<int>(inliers.size()) < o.min_plane_voxels) {
      break;
    }
    float h = 0;
    for (int i : inliers) h += ground.Distance((*voxels)[i].getVector3fMap());
    h /= static_cast<float>(inliers.size());
    if (h > 2 * o.ground_distance) heights.push_back(h);
    std::sort(inliers.begin(), inliers.end());
    pcl::Indices left;
    std::set_difference(rest.begin(), rest.end(), inliers.begin(), inliers.end(),
                        std::back_inserter(left));
    rest = std::move(left);
  }
  std::sort(heights.rbegin(), heights.rend());
  std::vector<pcl::Indices> segments;
  pcl::Indices current = group;
  for (float h : heights) {
    pcl::Indices above, below;
    for (int i : current) {
      const float hi = ground.Distance((*voxels)[i].getVector3fMap());
      (hi > h + o.plane_distance ? above : below).push_back(i);
    }
    for (auto& s : PlaneGroups(*voxels, above, ground.n, o.cluster_tolerance)) {
      segments.push_back(std::move(s));
    }
    current = std::move(below);
  }
  for (auto& s : PlaneGroups(*voxels, current, ground.n, o.cluster_tolerance)) {
    segments.push_back(std::move(s));
  }
  return segments;
}

}  // namespace

absl::Status GeometricOptions::Validate() const {
  if (!(voxel_size > 0)) return absl::InvalidArgumentError("voxel_size: must be > 0");
  if (outlier_neighbours < 1) return absl::InvalidArgumentError("outlier_neighbours: must be >= 1");
  if (!(outlier_stddev > 0)) return absl::InvalidArgumentError("outlier_stddev: must be > 0");
  if (!ground_plane.allFinite() || !(ground_plane.head<3>().norm() > 0)) {
    return absl::InvalidArgumentError("ground_plane: needs a finite non-zero normal");
  }
  if (!up.allFinite() || !(up.norm() > 0))
    return absl::InvalidArgumentError("up: must be non-zero");
  for (auto [name, v] : {std::pair{"ground_distance", ground_distance},
                         {"normal_smoothing", normal_smoothing},
                         {"wall_distance", wall_distance},
                         {"wall_min_area", wall_min_area},
                         {"wall_cluster_tolerance", wall_cluster_tolerance},
                         {"cluster_tolerance", cluster_tolerance},
                         {"plane_distance", plane_distance}}) {
    if (!(v > 0)) return absl::InvalidArgumentError(absl::StrCat(name, ": must be > 0"));
  }
  for (auto [name, v] : {std::pair{"ground_search_deg", ground_search_deg},
                         {"ground_normal_deg", ground_normal_deg},
                         {"wall_angle_deg", wall_angle_deg},
                         {"plane_angle_deg", plane_angle_deg}}) {
    if (!(v > 0 && v < 90)) return absl::InvalidArgumentError(absl::StrCat(name, ": in (0, 90)"));
  }
  if (!(wall_behind_share >= 0))
    return absl::InvalidArgumentError("wall_behind_share: must be >= 0");
  if (normal_stride < 1) return absl::InvalidArgumentError("normal_stride: must be >= 1");
  if (max_walls < 0) return absl::InvalidArgumentError("max_walls: must be >= 0");
  if (min_cluster_voxels < 1) return absl::InvalidArgumentError("min_cluster_voxels: must be >= 1");
  if (min_plane_voxels < 3) return absl::InvalidArgumentError("min_plane_voxels: must be >= 3");
  return absl::OkStatus();
}

absl::StatusOr<GeometricResult> SegmentGeometric(const Frame& frame, const GeometricOptions& o,
                                                 const CancelToken& cancel) {
  if (auto st = o.Validate(); !st.ok()) return st;
  const size_t n = static_cast<size_t>(frame.width()) * frame.height();
  if (n == 0 || frame.points.type() != CV_32FC3) {
    return absl::InvalidArgumentError("frame: no points");
  }
  auto t = Clock::now();
  GeometricSeconds seconds;
  std::vector<Eigen::Vector3f> world(n);
  const Eigen::Isometry3f to_world = frame.camera_to_world.cast<float>();
  for (size_t i = 0; i < n; ++i) {
    const cv::Vec3f p = frame.points.at<cv::Vec3f>(static_cast<int>(i / frame.width()),
                                                   static_cast<int>(i % frame.width()));
    world[i] = to_world * Eigen::Vector3f(p[0], p[1], p[2]);
  }
  std::vector<int> pixel_voxel;
  const VoxelGrid grid = Voxelize(world, o.voxel_size, &pixel_voxel);
  const Cloud::Ptr voxels = grid.centroids;
  GeometricResult r;
  r.voxels = static_cast<int>(voxels->size());
  if (voxels->size() < 10) return absl::InvalidArgumentError("frame: too few points with depth");
  seconds.voxels = Lap(t);

  // Outliers on the voxels and normals (independent: one thread each).
  pcl::Indices kept;
  std::vector<Eigen::Vector3f> normal;
  cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range& range) {
    for (int task = range.start; task < range.end; ++task) {
      if (task == 0) {
        kept = KeptVoxels(grid, o.voxel_size, o.outlier_neighbours, o.outlier_stddev);
      } else {
        // Integral-image normals of the organized frame (camera frame),
        // turned to the world and averaged per voxel.
        normal =
            VoxelNormals(frame, pixel_voxel, voxels->size(), o.normal_smoothing, o.normal_stride);
      }
    }
  });
  std::vector<char> is_kept(voxels->size(), 0);
  for (int i : kept) is_kept[i] = 1;
  r.outliers = static_cast<int>(voxels->size() - kept.size());
  seconds.outliers = Lap(t);
  if (cancel.Cancelled()) return absl::CancelledError("geometric segmentation cancelled");
  const Eigen::Vector3f eye = frame.camera_to_world.translation().cast<float>();

  // Ground.
  Plane ground;
  if (o.estimate_ground) {
    pcl::Indices inliers;
    if (!FitPlane(voxels, kept, pcl::SACMODEL_PERPENDICULAR_PLANE, o.up.normalized().cast<float>(),
                  o.ground_search_deg, o.ground_distance, &ground, &inliers)) {
      return absl::InvalidArgumentError("frame: no ground plane found (estimate_ground)");
    }
    if (ground.n.dot(o.up.cast<float>()) < 0) ground = {-ground.n, -ground.d};
  } else {
    const double norm = o.ground_plane.head<3>().norm();
    ground = {(o.ground_plane.head<3>() / norm).cast<float>(),
              static_cast<float>(o.ground_plane[3] / norm)};
  }
  r.ground_plane << ground.n.cast<double>(), ground.d;
  std::vector<int32_t> voxel_class(voxels->size(), kObject), voxel_segment(voxels->size(), -1);
  const float ground_cos = static_cast<float>(std::cos(Rad(o.ground_normal_deg)));
  pcl::Indices rest;
  for (int i : kept) {
    const Eigen::Vector3f p = (*voxels)[i].getVector3fMap();
    if (std::abs(ground.Distance(p)) < o.ground_distance && normal[i].dot(ground.n) > ground_cos) {
      voxel_class[i] = kGround;
      voxel_segment[i] = 0;
    } else {
      rest.push_back(i);
    }
  }
  seconds.ground = Lap(t);
  if (cancel.Cancelled()) return absl::CancelledError("geometric segmentation cancelled");

  // Walls, largest first: the connected pieces of a RANSAC plane that are
  // large enough (coplanar furniture fronts are separate small pieces).
  int next_segment = 1;
  const double voxel_area = o.voxel_size * o.voxel_size;
  pcl::Indices candidates = rest;  // Voxels RANSAC may still try.
  for (int attempt = 0; attempt < 3 * o.max_walls && r.walls < o.max_walls; ++attempt) {
    Plane wall;
    pcl::Indices inliers;
    if (!FitPlane(voxels, candidates, pcl::SACMODEL_PARALLEL_PLANE, ground.n, o.wall_angle_deg,
                  o.wall_distance, &wall, &inliers) ||
        static_cast<double>(inliers.size()) * voxel_area < o.wall_min_area) {
      break;
    }
    std::vector<char> is_wall(voxels->size(), 0), tried(voxels->size(), 0);
    for (int i : inliers) tried[i] = 1;
    // A wall bounds the room: (almost) nothing lies behind it. A vertical
    // slice through furniture fronts has the real wall behind it.
    if (wall.Distance(eye) < 0) wall = {-wall.n, -wall.d};
    size_t behind = 0;
    for (int i : kept)
      behind += wall.Distance((*voxels)[i].getVector3fMap()) < -2 * o.wall_distance;
    bool found = false;
    if (static_cast<double>(behind) <= o.wall_behind_share * static_cast<double>(inliers.size())) {
      for (const auto& piece : PlaneGroups(*voxels, inliers, wall.n, o.wall_cluster_tolerance)) {
        if (static_cast<double>(piece.size()) * voxel_area < o.wall_min_area) continue;
        for (int i : piece) is_wall[i] = 1;
        found = true;
      }
    }
    pcl::Indices left_candidates, left;
    for (int i : candidates) {
      if (!tried[i]) left_candidates.push_back(i);
    }
    candidates = std::move(left_candidates);
    if (!found) continue;
    for (int i : rest) {
      if (is_wall[i]) {
        voxel_class[i] = kWall;
        voxel_segment[i] = next_segment;
      } else {
        left.push_back(i);
      }
    }
    rest = std::move(left);
    ++next_segment;
    ++r.walls;
    if (cancel.Cancelled()) return absl::CancelledError("geometric segmentation cancelled");
  }

  seconds.walls = Lap(t);

  // Objects: groups on the ground projection, split on their support planes.
  for (const auto& group : PlaneGroups(*voxels, rest, ground.n, o.cluster_tolerance)) {
    if (static_cast<int>(group.size()) < o.min_cluster_voxels) continue;
    for (const auto& segment : SplitOnSupports(voxels, group, ground, o)) {
      for (int i : segment) voxel_segment[i] = next_segment;
      ++next_segment;
      ++r.objects;
    }
    if (cancel.Cancelled()) return absl::CancelledError("geometric segmentation cancelled");
  }

  seconds.objects = Lap(t);

  // Outlier voxels take the nearest kept voxel's class and segment.
  if (!kept.empty() && kept.size() < voxels->size()) {
    auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    tree->setInputCloud(voxels, std::make_shared<pcl::Indices>(kept));
    pcl::Indices nearest(1);
    std::vector<float> distance(1);
    for (size_t i = 0; i < voxels->size(); ++i) {
      if (is_kept[i] || tree->nearestKSearch((*voxels)[i], 1, nearest, distance) < 1) continue;
      voxel_class[i] = voxel_class[nearest[0]];
      voxel_segment[i] = voxel_segment[nearest[0]];
    }
  }
  r.labels.assign(n, -1);
  r.segments.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    if (pixel_voxel[i] < 0) continue;
    r.labels[i] = voxel_class[pixel_voxel[i]];
    r.segments[i] = voxel_segment[pixel_voxel[i]];
  }
  seconds.pixels = Lap(t);
  r.seconds = seconds;
  return r;
}

}  // namespace percept::rgbd
