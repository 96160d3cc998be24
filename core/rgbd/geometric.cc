#include "core/rgbd/geometric.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <limits>
#include <unordered_map>
#include <utility>

#include <pcl/features/integral_image_normal.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <opencv2/imgproc.hpp>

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

struct KeyHash {
  size_t operator()(const Eigen::Vector3i& k) const {
    return (static_cast<size_t>(k.x()) * 73856093u) ^ (static_cast<size_t>(k.y()) * 19349663u) ^
           (static_cast<size_t>(k.z()) * 83492791u);
  }
};
struct KeyEq {
  bool operator()(const Eigen::Vector3i& a, const Eigen::Vector3i& b) const { return a == b; }
};
using VoxelMap = std::unordered_map<Eigen::Vector3i, int, KeyHash, KeyEq>;

Eigen::Vector3i KeyOf(const Eigen::Vector3f& p, double leaf) {
  return (p.cast<double>() / leaf).array().floor().cast<int>();
}

// Voxel centroids of the world points of every pixel with depth; pixel_voxel[i] = voxel or -1.
Cloud::Ptr Voxelize(const std::vector<Eigen::Vector3f>& world, double leaf,
                    std::vector<int>* pixel_voxel) {
  VoxelMap index;
  std::vector<Eigen::Vector4d> sums;
  pixel_voxel->assign(world.size(), -1);
  for (size_t i = 0; i < world.size(); ++i) {
    if (!world[i].allFinite()) continue;
    auto [it, added] = index.try_emplace(KeyOf(world[i], leaf), static_cast<int>(sums.size()));
    if (added) sums.emplace_back(Eigen::Vector4d::Zero());
    sums[it->second] += Eigen::Vector4d(world[i].x(), world[i].y(), world[i].z(), 1);
    (*pixel_voxel)[i] = it->second;
  }
  auto voxels = std::make_shared<Cloud>();
  voxels->resize(sums.size());
  for (size_t v = 0; v < sums.size(); ++v) {
    const Eigen::Vector3d c = sums[v].head<3>() / sums[v].w();
    (*voxels)[v].getVector3fMap() = c.cast<float>();
  }
  return voxels;
}

std::vector<Eigen::Vector3f> VoxelNormals(const Frame& frame, const std::vector<int>& pixel_voxel,
                                          size_t voxels, double smoothing) {
  auto organized = std::make_shared<Cloud>();
  organized->width = static_cast<uint32_t>(frame.width());
  organized->height = static_cast<uint32_t>(frame.height());
  organized->is_dense = false;
  organized->resize(pixel_voxel.size());
  for (size_t i = 0; i < pixel_voxel.size(); ++i) {
    const cv::Vec3f p = frame.points.at<cv::Vec3f>(static_cast<int>(i / frame.width()),
                                                   static_cast<int>(i % frame.width()));
    (*organized)[i].getVector3fMap() = Eigen::Vector3f(p[0], p[1], p[2]);
  }
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(0.03f);
  ne.setNormalSmoothingSize(static_cast<float>(smoothing));
  ne.setInputCloud(organized);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  const Eigen::Matrix3f rotation = frame.camera_to_world.linear().cast<float>();
  std::vector<Eigen::Vector3f> sum(voxels, Eigen::Vector3f::Zero());
  for (size_t i = 0; i < pixel_voxel.size(); ++i) {
    if (pixel_voxel[i] < 0) continue;
    Eigen::Vector3f n = normals[i].getNormalVector3fMap();
    if (!n.allFinite()) continue;
    // Towards the camera (the optical centre is the origin of the camera frame).
    if (n.dot((*organized)[i].getVector3fMap()) > 0) n = -n;
    sum[pixel_voxel[i]] += rotation * n;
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
  Cloud::Ptr voxels = Voxelize(world, o.voxel_size, &pixel_voxel);
  GeometricResult r;
  r.voxels = static_cast<int>(voxels->size());
  if (voxels->size() < 10) return absl::InvalidArgumentError("frame: too few points with depth");
  seconds.voxels = Lap(t);

  // Outliers on the voxels.
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor(true);
  sor.setInputCloud(voxels);
  sor.setMeanK(o.outlier_neighbours);
  sor.setStddevMulThresh(o.outlier_stddev);
  pcl::Indices kept;
  sor.filter(kept);
  std::vector<char> is_kept(voxels->size(), 0);
  for (int i : kept) is_kept[i] = 1;
  r.outliers = static_cast<int>(voxels->size() - kept.size());
  seconds.outliers = Lap(t);
  if (cancel.Cancelled()) return absl::CancelledError("geometric segmentation cancelled");

  // Normals: integral-image normals of the organized frame (camera frame),
  // turned to the world and averaged per voxel.
  const std::vector<Eigen::Vector3f> normal =
      VoxelNormals(frame, pixel_voxel, voxels->size(), o.normal_smoothing);
  seconds.normals = Lap(t);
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
