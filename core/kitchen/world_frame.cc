#include "core/kitchen/world_frame.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "absl/strings/str_format.h"

namespace percept::kitchen {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr Finite(const cloud::Points& points) {
  auto c = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  c->reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) c->push_back({p.x(), p.y(), p.z()});
  }
  return c;
}

struct FittedPlane {
  Eigen::Vector3f normal;  // Unit, towards the sensor (the origin).
  size_t inliers = 0;
};

// The normal of `indices` by PCA, towards the origin.
FittedPlane PcaPlane(const pcl::PointCloud<pcl::PointXYZ>& c, const pcl::Indices& indices) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : indices) mean += c[i].getVector3fMap().cast<double>();
  mean /= static_cast<double>(indices.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : indices) {
    const Eigen::Vector3d q = c[i].getVector3fMap().cast<double>() - mean;
    cov += q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d n = eig.eigenvectors().col(0).normalized();
  if (n.dot(-mean) < 0) n = -n;
  return {n.cast<float>(), indices.size()};
}

std::vector<FittedPlane> LargestPlanes(pcl::PointCloud<pcl::PointXYZ>::Ptr cloud,
                                       const WorldFrameOptions& o) {
  std::vector<FittedPlane> planes;
  const size_t min_inliers =
      std::max<size_t>(30, static_cast<size_t>(o.min_plane_share * cloud->size()));
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(o.plane_distance);
  sac.setMaxIterations(500);
  sac.setOptimizeCoefficients(true);
  for (int k = 0; k < o.max_planes && cloud->size() >= min_inliers; ++k) {
    sac.setInputCloud(cloud);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    sac.segment(inliers, coefficients);
    if (inliers.indices.size() < min_inliers) break;
    planes.push_back(PcaPlane(*cloud, inliers.indices));
    std::vector<uint8_t> taken(cloud->size(), 0);
    for (int i : inliers.indices) taken[i] = 1;
    auto rest = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    for (size_t i = 0; i < cloud->size(); ++i) {
      if (!taken[i]) rest->push_back((*cloud)[i]);
    }
    cloud = rest;
  }
  return planes;
}

// Planes whose normals are parallel within `deg` (either sign), with the
// inlier-weighted mean normal oriented like the group's largest plane (its
// sensor-facing side).
struct NormalGroup {
  Eigen::Vector3f normal;
  size_t inliers = 0;
};
std::vector<NormalGroup> ParallelGroups(const std::vector<FittedPlane>& planes, double deg) {
  const float parallel = static_cast<float>(std::cos(deg * M_PI / 180));
  std::vector<NormalGroup> groups;
  for (const auto& p : planes) {  // Largest first.
    NormalGroup* group = nullptr;
    for (auto& g : groups) {
      if (std::abs(g.normal.normalized().dot(p.normal)) >= parallel) group = &g;
    }
    if (!group) {
      groups.push_back({p.normal * static_cast<float>(p.inliers), p.inliers});
      continue;
    }
    const float sign = group->normal.dot(p.normal) >= 0 ? 1.0f : -1.0f;
    group->normal += sign * p.normal * static_cast<float>(p.inliers);
    group->inliers += p.inliers;
  }
  for (auto& g : groups) g.normal.normalize();
  return groups;
}

}  // namespace

absl::Status WorldFrameOptions::Validate() const {
  if (!(voxel > 0 && voxel < 1)) return absl::InvalidArgumentError("world frame: voxel in (0, 1)");
  if (!(plane_distance > 0)) return absl::InvalidArgumentError("world frame: plane_distance > 0");
  if (max_planes < 1) return absl::InvalidArgumentError("world frame: max_planes >= 1");
  if (!(min_plane_share > 0 && min_plane_share < 1))
    return absl::InvalidArgumentError("world frame: min_plane_share in (0, 1)");
  if (!(parallel_deg > 0 && parallel_deg < 45))
    return absl::InvalidArgumentError("world frame: parallel_deg in (0, 45)");
  if (!(prior_tolerance_deg >= 0 && prior_tolerance_deg < 90))
    return absl::InvalidArgumentError("world frame: prior_tolerance_deg in [0, 90)");
  if (!(floor_quantile >= 0 && floor_quantile < 0.5))
    return absl::InvalidArgumentError("world frame: floor_quantile in [0, 0.5)");
  return absl::OkStatus();
}

std::string WorldFrame::Describe() const {
  return absl::StrFormat(
      "up (%.3f, %.3f, %.3f) of the scan frame, %.1f degrees from +Z (%s), "
      "z offset %.3f m",
      up.x(), up.y(), up.z(), tilt_deg,
      sensor_frame ? "sensor frame: the normal of the largest parallel planes"
                   : "about Z up: the plane normals near +Z",
      z_offset);
}

absl::StatusOr<WorldFrame> EstimateWorldFrame(const cloud::Points& points,
                                              const WorldFrameOptions& o) {
  if (auto s = o.Validate(); !s.ok()) return s;
  auto finite = Finite(points);
  if (finite->size() < 100)
    return absl::InvalidArgumentError(
        absl::StrFormat("world frame: %d finite points, need 100", finite->size()));
  auto down = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(finite);
  grid.setLeafSize(o.voxel, o.voxel, o.voxel);
  grid.filter(*down);
  const std::vector<FittedPlane> planes = LargestPlanes(down, o);
  if (planes.empty()) return absl::InvalidArgumentError("world frame: no plane in the scan");
  WorldFrame f;
  const std::vector<NormalGroup> groups = ParallelGroups(planes, o.parallel_deg);
  const float near_z = static_cast<float>(std::cos(o.prior_tolerance_deg * M_PI / 180));
  const NormalGroup* up = nullptr;
  for (const auto& g : groups) {
    if (std::abs(g.normal.z()) >= near_z && (!up || g.inliers > up->inliers)) up = &g;
  }
  if (up) {
    f.up = up->normal.z() >= 0 ? up->normal : Eigen::Vector3f(-up->normal);
  } else {
    f.sensor_frame = true;
    up = &*std::max_element(groups.begin(), groups.end(),
                            [](const auto& a, const auto& b) { return a.inliers < b.inliers; });
    f.up = up->normal;
  }
  f.tilt_deg = std::acos(std::clamp(f.up.z(), -1.0f, 1.0f)) * 180 / M_PI;
  f.rotation =
      Eigen::Quaternionf::FromTwoVectors(f.up, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  std::vector<float> z;
  z.reserve(finite->size());
  for (const auto& p : *finite) z.push_back((f.rotation * p.getVector3fMap()).z());
  const size_t k = static_cast<size_t>(o.floor_quantile * (z.size() - 1));
  std::nth_element(z.begin(), z.begin() + k, z.end());
  f.z_offset = -z[k];
  return f;
}

cloud::Points ToWorldFrame(const cloud::Points& points, const WorldFrame& frame) {
  cloud::Points out;
  out.reserve(points.size());
  for (const auto& p : points) {
    Eigen::Vector3f q = frame.rotation * p;
    q.z() += frame.z_offset;
    out.push_back(q);
  }
  return out;
}

double PointSpacing(const cloud::Points& points, int samples) {
  // A hash grid of kCell cells: a sample's nearest neighbour is searched in
  // its 27 cells (farther ones count as kCell: the median is what matters).
  constexpr float kCell = 0.05f;
  auto key = [](const Eigen::Vector3f& p) {
    const Eigen::Vector3i c = (p / 0.05f).array().floor().template cast<int>();
    return (static_cast<uint64_t>(c.x() & 0x1fffff) << 42) |
           (static_cast<uint64_t>(c.y() & 0x1fffff) << 21) |
           static_cast<uint64_t>(c.z() & 0x1fffff);
  };
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  size_t finite = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    grid[key(points[i])].push_back(static_cast<uint32_t>(i));
    ++finite;
  }
  if (finite < 2 || samples < 1) return 0;
  const size_t step = std::max<size_t>(1, points.size() / static_cast<size_t>(samples));
  std::vector<float> d;
  for (size_t i = 0; i < points.size(); i += step) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite()) continue;
    // Duplicates (several returns of one beam) do not count: > 0.1 mm.
    float best = kCell * kCell;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(key(p + Eigen::Vector3f(dx, dy, dz) * kCell));
          if (it == grid.end()) continue;
          for (uint32_t j : it->second) {
            const float sq = (points[j] - p).squaredNorm();
            if (sq > 1e-8f && sq < best) best = sq;
          }
        }
      }
    }
    d.push_back(std::sqrt(best));
  }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

}  // namespace percept::kitchen
