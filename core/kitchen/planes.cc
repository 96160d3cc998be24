#include "core/kitchen/planes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>

#include <pcl/ModelCoefficients.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/sample_consensus/rmsac.h>
#include <pcl/sample_consensus/sac_model_normal_plane.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <Eigen/Eigenvalues>

#include "absl/strings/str_cat.h"
#include "core/kitchen/octree.h"

namespace percept::kitchen {
namespace {

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;
using NormalCloud = pcl::PointCloud<pcl::Normal>;
using Base = pcl::SampleConsensusModelNormalPlane<pcl::PointXYZ, pcl::Normal>;
constexpr double kDegree = M_PI / 180.0;

// PCL's normal-plane model with the paper's sampling: localized in the
// octree (or uniform), and samples whose normals disagree with the plane
// through them rejected before RMSAC scores them.
class LocalizedPlaneModel final : public Base {
 public:
  LocalizedPlaneModel(const PclCloud::ConstPtr& cloud, const NormalCloud::ConstPtr& normals,
                      const MortonIndex* index, const PlaneOptions& o, std::mt19937_64* rng)
      : Base(cloud, false),
        cloud_(cloud),
        normals_copy_(normals),
        index_(index),
        localized_(o.localized_sampling),
        min_cos_(std::cos(o.sample_normal_deg * kDegree)),
        rng_(rng) {
    setInputNormals(normals);
    setNormalDistanceWeight(o.normal_weight);
  }

  void getSamples(int& iterations, pcl::Indices& samples) override {
    for (int attempt = 0; attempt < 2000; ++attempt) {
      std::array<uint32_t, 3> s;
      if (!Draw(&s) || !Good(s)) continue;
      samples.assign(s.begin(), s.end());
      return;
    }
    samples.clear();
  }

 private:
  bool Draw(std::array<uint32_t, 3>* s) {
    if (localized_) return SampleLocalized(*index_, 1, *rng_, s);
    std::uniform_int_distribution<uint32_t> pick(0, static_cast<uint32_t>(cloud_->size() - 1));
    *s = {pick(*rng_), pick(*rng_), pick(*rng_)};
    return (*s)[0] != (*s)[1] && (*s)[1] != (*s)[2] && (*s)[0] != (*s)[2];
  }

  bool Good(const std::array<uint32_t, 3>& s) const {
    const Eigen::Vector3f a = (*cloud_)[s[0]].getVector3fMap();
    const Eigen::Vector3f n =
        ((*cloud_)[s[1]].getVector3fMap() - a).cross((*cloud_)[s[2]].getVector3fMap() - a);
    const float norm = n.norm();
    if (norm < 1e-8f) return false;
    for (uint32_t i : s) {
      if (std::abs((*normals_copy_)[i].getNormalVector3fMap().dot(n) / norm) < min_cos_)
        return false;
    }
    return true;
  }

  PclCloud::ConstPtr cloud_;
  NormalCloud::ConstPtr normals_copy_;
  const MortonIndex* index_;
  bool localized_;
  float min_cos_;
  std::mt19937_64* rng_;
};

// PCL's RMSAC, with the iterations it ran readable.
class Rmsac final : public pcl::RandomizedMEstimatorSampleConsensus<pcl::PointXYZ> {
 public:
  using pcl::RandomizedMEstimatorSampleConsensus<
      pcl::PointXYZ>::RandomizedMEstimatorSampleConsensus;
  int iterations() const { return iterations_; }
};

struct PlaneFit {
  Eigen::Vector3f normal;
  float d;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();  // A point on the plane (after FitPca).
  bool has_mean = false;
};

// Least-squares plane (PCA) of weighted points.
template <typename Get>
bool FitPca(size_t n, Get get, PlaneFit* fit) {
  if (n < 3) return false;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d p = get(k).template cast<double>();
    sum += p;
    outer += p * p.transpose();
  }
  const Eigen::Vector3d mean = sum / static_cast<double>(n);
  const Eigen::Matrix3d cov = outer / static_cast<double>(n) - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3f normal = eig.eigenvectors().col(0).cast<float>();
  if (normal.dot(fit->normal) < 0) normal = -normal;
  fit->normal = normal.normalized();
  fit->mean = mean.cast<float>();
  fit->has_mean = true;
  fit->d = -fit->normal.dot(fit->mean);
  return true;
}

// Horizontal / vertical / neither; snaps the normal to Z or to the XY plane
// (about the fit's mean point, or the point nearest the origin) and orients
// it (+Z, or towards `inside` for vertical planes).
bool Classify(const PlaneOptions& o, const Eigen::Vector3f& inside, PlaneFit* fit,
              Orientation* orientation) {
  const float z = std::abs(fit->normal.z());
  const Eigen::Vector3f on = fit->has_mean ? fit->mean : Eigen::Vector3f(-fit->d * fit->normal);
  if (z >= std::cos(o.orientation_tolerance_deg * kDegree)) {
    *orientation = Orientation::kHorizontal;
    fit->normal = Eigen::Vector3f::UnitZ();
  } else if (z <= std::sin(o.orientation_tolerance_deg * kDegree)) {
    *orientation = Orientation::kVertical;
    fit->normal.z() = 0;
    fit->normal.normalize();
  } else {
    return false;
  }
  fit->d = -fit->normal.dot(on);
  if (*orientation == Orientation::kVertical && fit->normal.dot(inside) + fit->d < 0) {
    fit->normal = -fit->normal;
    fit->d = -fit->d;
  }
  return true;
}

struct CoarsePlane {
  PlaneFit fit;
  Orientation orientation;
};

// RMSAC planes on the centroids of `cells`, one after another.
std::vector<CoarsePlane> CoarsePlanes(const std::vector<LodCell>& cells,
                                      const std::vector<uint64_t>& cell_codes, int level,
                                      const PlaneOptions& o, const Eigen::Vector3f& inside,
                                      std::mt19937_64& rng, int* iterations,
                                      const CancelToken& cancel) {
  std::vector<CoarsePlane> planes;
  std::vector<uint32_t> remaining(cells.size());
  std::iota(remaining.begin(), remaining.end(), 0u);
  int failures = 0;
  while (static_cast<int>(planes.size()) < o.max_planes &&
         static_cast<int>(remaining.size()) >= o.min_plane_cells && failures < 3) {
    if (cancel.Cancelled()) return planes;
    auto cloud = std::make_shared<PclCloud>();
    auto normals = std::make_shared<NormalCloud>();
    std::vector<uint64_t> codes;
    cloud->reserve(remaining.size());
    for (uint32_t c : remaining) {
      const auto& cell = cells[c];
      cloud->push_back(pcl::PointXYZ(cell.centroid.x(), cell.centroid.y(), cell.centroid.z()));
      pcl::Normal n(cell.normal.x(), cell.normal.y(), cell.normal.z());
      n.curvature = cell.curvature;
      normals->push_back(n);
      codes.push_back(cell_codes[c]);
    }
    const MortonIndex index(std::move(codes), level);
    auto model = std::make_shared<LocalizedPlaneModel>(cloud, normals, &index, o, &rng);
    Rmsac rmsac(model, o.coarse_distance);
    rmsac.setMaxIterations(o.max_iterations);
    // The randomized pretest T(1,1): one random datum must be an inlier.
    rmsac.setFractionNrPretest(100.0 / static_cast<double>(cloud->size()));
    rmsac.setProbability(0.99);
    const bool found = rmsac.computeModel();
    *iterations += rmsac.iterations();
    pcl::Indices inliers;
    Eigen::VectorXf coefficients;
    if (found) {
      rmsac.getInliers(inliers);
      rmsac.getModelCoefficients(coefficients);
    }
    if (!found || static_cast<int>(inliers.size()) < o.min_plane_cells) {
      ++failures;
      continue;
    }
    failures = 0;
    Eigen::VectorXf refined;
    model->optimizeModelCoefficients(inliers, coefficients, refined);
    model->selectWithinDistance(refined, o.coarse_distance, inliers);
    CoarsePlane plane{{refined.head<3>().normalized(), refined[3] / refined.head<3>().norm()},
                      Orientation::kHorizontal};
    std::vector<uint8_t> taken(remaining.size(), 0);
    for (auto i : inliers) taken[i] = 1;
    std::vector<uint32_t> rest;
    for (size_t k = 0; k < remaining.size(); ++k) {
      if (!taken[k]) rest.push_back(remaining[k]);
    }
    const bool removed_some = rest.size() < remaining.size();
    remaining = std::move(rest);
    if (!removed_some) break;
    if (static_cast<int>(inliers.size()) < o.min_plane_cells) continue;
    if (Classify(o, inside, &plane.fit, &plane.orientation)) planes.push_back(plane);
  }
  return planes;
}

// Refines a plane on the centroids of a finer level near it.
void RefineOnLevel(const std::vector<LodCell>& cells, const PlaneOptions& o, PlaneFit* fit) {
  const float min_cos = static_cast<float>(std::cos(o.sample_normal_deg * kDegree));
  std::vector<Eigen::Vector3f> near;
  for (const auto& c : cells) {
    if (std::abs(fit->normal.dot(c.centroid) + fit->d) < o.coarse_distance &&
        std::abs(c.normal.dot(fit->normal)) >= min_cos) {
      near.push_back(c.centroid);
    }
  }
  PlaneFit refit = *fit;
  if (near.size() >= 3 && FitPca(
                              near.size(), [&](size_t k) { return near[k]; }, &refit)) {
    if (refit.normal.dot(fit->normal) > 0.97f) *fit = refit;
  }
}

// The earlier plane (index < count) that `fit` repeats: normals within 3
// degrees and offsets within point_distance; -1 when none.
int SamePlane(const std::vector<Plane>& planes, size_t count, const PlaneFit& fit,
              const PlaneOptions& o) {
  for (size_t k = 0; k < count; ++k) {
    const float c = planes[k].normal.dot(fit.normal);
    if (std::abs(c) < std::cos(3 * kDegree)) continue;
    const float d = c > 0 ? fit.d : -fit.d;
    if (std::abs(d - planes[k].d) <= o.point_distance) return static_cast<int>(k);
  }
  return -1;
}

absl::StatusOr<std::vector<uint32_t>> Finite(const cloud::Points& points, const PlaneOptions& o) {
  if (auto s = o.Validate(); !s.ok()) return s;
  std::vector<uint32_t> finite = cloud::FiniteIndices(points);
  if (static_cast<int>(finite.size()) < o.min_plane_points) {
    return absl::InvalidArgumentError(absl::StrCat("planar decomposition needs at least ",
                                                   o.min_plane_points, " finite points, got ",
                                                   finite.size()));
  }
  return finite;
}

Eigen::Vector3f Centroid(const cloud::Points& points, const std::vector<uint32_t>& idx) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (uint32_t i : idx) sum += points[i].cast<double>();
  return (sum / std::max<size_t>(idx.size(), 1)).cast<float>();
}

}  // namespace

absl::Status PlaneOptions::Validate() const {
  if (!(coarse_cell > 0)) return absl::InvalidArgumentError("coarse_cell: must be > 0");
  if (refine_levels < 0 || refine_levels > 4)
    return absl::InvalidArgumentError("refine_levels: must be in [0, 4]");
  if (!(coarse_distance > 0)) return absl::InvalidArgumentError("coarse_distance: must be > 0");
  if (!(point_distance > 0)) return absl::InvalidArgumentError("point_distance: must be > 0");
  if (!(normal_weight >= 0 && normal_weight <= 1))
    return absl::InvalidArgumentError("normal_weight: must be in [0, 1]");
  if (!(sample_normal_deg > 0 && sample_normal_deg <= 90))
    return absl::InvalidArgumentError("sample_normal_deg: must be in (0, 90]");
  if (!(point_normal_deg > 0 && point_normal_deg <= 90))
    return absl::InvalidArgumentError("point_normal_deg: must be in (0, 90]");
  if (!(orientation_tolerance_deg > 0 && orientation_tolerance_deg < 45))
    return absl::InvalidArgumentError("orientation_tolerance_deg: must be in (0, 45)");
  if (max_planes < 1) return absl::InvalidArgumentError("max_planes: must be >= 1");
  if (min_plane_cells < 3) return absl::InvalidArgumentError("min_plane_cells: must be >= 3");
  if (min_plane_points < 3) return absl::InvalidArgumentError("min_plane_points: must be >= 3");
  if (max_iterations < 1) return absl::InvalidArgumentError("max_iterations: must be >= 1");
  if (rounds < 1 || rounds > 5) return absl::InvalidArgumentError("rounds: must be in [1, 5]");
  return absl::OkStatus();
}

absl::StatusOr<PlaneDecomposition> DecomposePlanes(const cloud::Points& points,
                                                   const PlaneOptions& o,
                                                   const CancelToken& cancel) {
  const auto start = std::chrono::steady_clock::now();
  auto finite = Finite(points, o);
  if (!finite.ok()) return finite.status();
  const int coarse = LinearOctree::DepthForCell(points, *finite, o.coarse_cell);
  const int depth = std::min(coarse + o.refine_levels, 21);
  const LinearOctree tree = LinearOctree::Build(points, *finite, depth);
  const Eigen::Vector3f inside = Centroid(points, *finite);
  std::mt19937_64 rng(o.seed);
  PlaneDecomposition out;
  out.plane_of_point.assign(points.size(), -1);
  std::vector<uint8_t> keep(points.size(), 0);
  for (uint32_t i : *finite) keep[i] = 1;
  const float min_cos = static_cast<float>(std::cos(o.point_normal_deg * kDegree));

  for (int round = 0; round < o.rounds; ++round) {
    const std::vector<LodCell> cells = tree.LevelOfDetail(points, coarse, keep);
    std::vector<uint64_t> codes(cells.size());
    for (size_t c = 0; c < cells.size(); ++c)
      codes[c] = tree.index().code(cells[c].begin) >> (3 * (depth - coarse));
    std::vector<CoarsePlane> planes =
        CoarsePlanes(cells, codes, coarse, o, inside, rng, &out.iterations, cancel);
    if (cancel.Cancelled()) return absl::CancelledError("planar decomposition cancelled");
    if (planes.empty()) break;
    for (int level = coarse + 1; level <= depth; ++level) {
      const std::vector<LodCell> finer = tree.LevelOfDetail(points, level, keep);
      for (auto& p : planes) RefineOnLevel(finer, o, &p.fit);
    }
    // RMSAC can find one plane twice when its first pass left cells behind.
    std::vector<CoarsePlane> distinct;
    for (const CoarsePlane& p : planes) {
      bool repeat = false;
      for (const CoarsePlane& q : distinct) {
        const float c = p.fit.normal.dot(q.fit.normal);
        repeat = repeat || (std::abs(c) >= std::cos(3 * kDegree) &&
                            std::abs((c > 0 ? p.fit.d : -p.fit.d) - q.fit.d) <= o.point_distance);
      }
      if (!repeat) distinct.push_back(p);
    }
    planes = std::move(distinct);
    // Points: the nearest plane within point_distance whose normal agrees
    // with the point's finest cell.
    const std::vector<LodCell> fine = tree.LevelOfDetail(points, depth, keep);
    const size_t first = out.planes.size();
    std::vector<std::vector<uint32_t>> members(planes.size());
    for (const auto& cell : fine) {
      const bool planar = cell.curvature < 0.05f && cell.end - cell.begin >= 4;
      for (uint32_t r = cell.begin; r < cell.end; ++r) {
        const uint32_t i = tree.order()[r];
        if (!keep[i]) continue;
        int best = -1;
        float best_distance = static_cast<float>(o.point_distance);
        for (size_t k = 0; k < planes.size(); ++k) {
          const float dist = std::abs(planes[k].fit.normal.dot(points[i]) + planes[k].fit.d);
          if (dist >= best_distance) continue;
          if (planar && std::abs(cell.normal.dot(planes[k].fit.normal)) < min_cos) continue;
          best = static_cast<int>(k);
          best_distance = dist;
        }
        if (best >= 0) members[best].push_back(i);
      }
    }
    for (size_t k = 0; k < planes.size(); ++k) {
      // A later round's plane that repeats an earlier one joins it: those of
      // its points within point_distance of the earlier plane itself (the
      // repeat may be tilted by up to 3 degrees and its offset is compared
      // at the origin, so its other members can lie several centimetres
      // off - handle bars in front of a row of doors); the rest stay free.
      if (round > 0) {
        const int same = SamePlane(out.planes, first, planes[k].fit, o);
        if (same >= 0) {
          auto& inliers = out.planes[same].inliers;
          for (uint32_t i : members[k]) {
            if (!(std::abs(out.planes[same].Distance(points[i])) <= o.point_distance)) continue;
            keep[i] = 0;
            out.plane_of_point[i] = same;
            inliers.push_back(i);
          }
          std::sort(inliers.begin(), inliers.end());
          continue;
        }
      }
      if (static_cast<int>(members[k].size()) < o.min_plane_points) continue;
      PlaneFit fit = planes[k].fit;
      FitPca(
          members[k].size(), [&](size_t j) { return points[members[k][j]]; }, &fit);
      Orientation orientation;
      if (!Classify(o, inside, &fit, &orientation)) continue;
      Plane plane;
      plane.normal = fit.normal;
      plane.d = fit.d;
      plane.orientation = orientation;
      plane.inliers = std::move(members[k]);
      for (uint32_t i : plane.inliers) {
        keep[i] = 0;
        out.plane_of_point[i] = static_cast<int32_t>(out.planes.size());
      }
      out.planes.push_back(std::move(plane));
    }
    if (out.planes.size() == first) break;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

absl::StatusOr<PlaneDecomposition> DecomposePlanesRansac(const cloud::Points& points,
                                                         const PlaneOptions& o,
                                                         const CancelToken& cancel) {
  const auto start = std::chrono::steady_clock::now();
  auto finite = Finite(points, o);
  if (!finite.ok()) return finite.status();
  auto cloud = std::make_shared<PclCloud>();
  cloud->resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    (*cloud)[i] = pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z());
  }
  const Eigen::Vector3f inside = Centroid(points, *finite);
  PlaneDecomposition out;
  out.plane_of_point.assign(points.size(), -1);
  auto remaining = std::make_shared<pcl::Indices>(finite->begin(), finite->end());
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(o.point_distance);
  sac.setMaxIterations(o.max_iterations);
  sac.setOptimizeCoefficients(true);
  sac.setInputCloud(cloud);
  for (int n = 0; n < o.max_planes * o.rounds; ++n) {
    if (cancel.Cancelled()) return absl::CancelledError("plane extraction cancelled");
    if (static_cast<int>(remaining->size()) < o.min_plane_points) break;
    sac.setIndices(remaining);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    sac.segment(inliers, coefficients);
    out.iterations += o.max_iterations;
    if (static_cast<int>(inliers.indices.size()) < o.min_plane_points) break;
    std::vector<uint8_t> taken(points.size(), 0);
    for (auto i : inliers.indices) taken[i] = 1;
    auto rest = std::make_shared<pcl::Indices>();
    for (auto i : *remaining) {
      if (!taken[i]) rest->push_back(i);
    }
    remaining = rest;
    PlaneFit fit{
        Eigen::Vector3f(coefficients.values[0], coefficients.values[1], coefficients.values[2]),
        coefficients.values[3]};
    const float norm = fit.normal.norm();
    fit.normal /= norm;
    fit.d /= norm;
    Orientation orientation;
    if (!Classify(o, inside, &fit, &orientation)) continue;
    Plane plane{fit.normal, fit.d, orientation, {}};
    plane.inliers.assign(inliers.indices.begin(), inliers.indices.end());
    for (uint32_t i : plane.inliers)
      out.plane_of_point[i] = static_cast<int32_t>(out.planes.size());
    out.planes.push_back(std::move(plane));
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

PlaneMatch MatchPlanes(const PlaneDecomposition& a, const PlaneDecomposition& b, int min_points,
                       double max_angle_deg, double max_offset) {
  PlaneMatch m;
  const float min_cos = static_cast<float>(std::cos(max_angle_deg * kDegree));
  for (const auto& p : a.planes) {
    if (static_cast<int>(p.inliers.size()) < min_points) continue;
    ++m.compared;
    const Eigen::Vector3f at = -p.d * p.normal;
    for (const auto& q : b.planes) {
      if (std::abs(p.normal.dot(q.normal)) >= min_cos && std::abs(q.Distance(at)) <= max_offset) {
        ++m.matched;
        break;
      }
    }
  }
  return m;
}

}  // namespace percept::kitchen
