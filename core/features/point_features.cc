#include "core/features/point_features.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <thread>
#include <unordered_map>

// PCL's precompiled KdTreeFLANN is built with OpenMP and opens a parallel
// region in every single-point query; instantiating it here (no OpenMP)
// makes the queries 2.5x cheaper.
#define PCL_NO_PRECOMPILE
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <Eigen/Eigenvalues>

#include "absl/strings/str_cat.h"

namespace percept::features {
namespace {

constexpr double kLeafPerRadius = 0.25;
constexpr int kMinNeighbours = 3;
constexpr int kFallbackNeighbours = 8;
constexpr double kGroundPercentile = 0.02;
constexpr int kCancelPollStride = 512;

// Runs fn(begin, end) over [0, n) in one contiguous chunk per hardware
// thread; returns false when any chunk reported cancellation.
bool ParallelFor(size_t n, const std::function<bool(size_t, size_t)>& fn) {
  const size_t threads =
      std::clamp<size_t>(std::thread::hardware_concurrency(), 1, std::max<size_t>(1, n / 256));
  if (threads <= 1) return fn(0, n);
  std::atomic<bool> ok{true};
  std::vector<std::thread> pool;
  const size_t chunk = (n + threads - 1) / threads;
  for (size_t t = 0; t < threads; ++t) {
    const size_t begin = std::min(n, t * chunk), end = std::min(n, begin + chunk);
    pool.emplace_back([&, begin, end] {
      if (!fn(begin, end)) ok = false;
    });
  }
  for (auto& thread : pool) thread.join();
  return ok;
}

struct CellKey {
  int64_t x, y, z;
  bool operator==(const CellKey&) const = default;
};

struct CellKeyHash {
  size_t operator()(const CellKey& k) const {
    uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(k.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(k.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<size_t>(h);
  }
};

int64_t CellIndex(float value, double cell) {
  return static_cast<int64_t>(std::floor(std::clamp(value / cell, -1e15, 1e15)));
}

// The centroids of the occupied voxels of side `leaf`, their point counts
// and the voxel of every point.
struct Support {
  std::vector<Eigen::Vector3f> centroids;
  std::vector<int> counts;
  std::vector<int> voxel_of_point;
};

Support Voxelize(const cloud::Points& points, double leaf) {
  Support s;
  std::unordered_map<CellKey, int, CellKeyHash> index;
  index.reserve(points.size());
  std::vector<Eigen::Vector3d> sums;
  s.voxel_of_point.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const CellKey key{CellIndex(p.x(), leaf), CellIndex(p.y(), leaf), CellIndex(p.z(), leaf)};
    auto [it, inserted] = index.try_emplace(key, static_cast<int>(sums.size()));
    if (inserted) {
      sums.emplace_back(Eigen::Vector3d::Zero());
      s.counts.push_back(0);
    }
    sums[it->second] += p.cast<double>();
    ++s.counts[it->second];
    s.voxel_of_point[i] = it->second;
  }
  s.centroids.resize(sums.size());
  for (size_t v = 0; v < sums.size(); ++v) {
    s.centroids[v] = (sums[v] / s.counts[v]).cast<float>();
  }
  return s;
}

// Shape features of one neighbourhood, before the per-point vertical offset.
struct Shape {
  float values[kFeaturesPerScale - 1];
  float mean_z;
};

Shape Describe(const std::vector<Eigen::Vector3f>& centroids, const std::vector<int>& counts,
               const pcl::Indices& neighbours, double radius) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int64_t points = 0;
  for (int j : neighbours) {
    mean += centroids[j].cast<double>();
    points += counts[j];
  }
  mean /= static_cast<double>(neighbours.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int j : neighbours) {
    const Eigen::Vector3d d = centroids[j].cast<double>() - mean;
    cov.noalias() += d * d.transpose();
  }
  cov /= static_cast<double>(neighbours.size());

  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(cov);
  // Ascending eigenvalues: l3 = [0], l1 = [2].
  Eigen::Vector3d l = solver.eigenvalues().cwiseMax(0.0);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);
  Eigen::Vector3d direction = solver.eigenvectors().col(2);
  const double sum = l.sum();
  const bool degenerate =
      !(sum > 1e-12 * radius * radius) || !normal.allFinite() || !direction.allFinite();
  if (degenerate) {
    l.setConstant(1.0);
    normal = Eigen::Vector3d::UnitZ();
    direction = Eigen::Vector3d::UnitX();
  }
  const double l1 = l[2], l2 = l[1], l3 = l[0];
  const double total = l.sum();
  const Eigen::Vector3d e(l1 / total, l2 / total, l3 / total);
  double entropy = 0;
  for (int i = 0; i < 3; ++i) {
    if (e[i] > 0) entropy -= e[i] * std::log(e[i]);
  }
  const double volume = 4.0 / 3.0 * M_PI * radius * radius * radius;
  Shape shape;
  shape.values[0] = static_cast<float>((l1 - l2) / l1);
  shape.values[1] = static_cast<float>((l2 - l3) / l1);
  shape.values[2] = static_cast<float>(l3 / l1);
  shape.values[3] = static_cast<float>(1.0 - std::abs(normal.z()));
  shape.values[4] = static_cast<float>(std::abs(direction.z()));
  shape.values[5] = static_cast<float>(std::cbrt(e[0] * e[1] * e[2]));
  shape.values[6] = static_cast<float>(entropy);
  shape.values[7] = static_cast<float>(e[2]);
  shape.values[8] = degenerate ? 0.0f : static_cast<float>(std::sqrt(l1) / radius);
  shape.values[9] = static_cast<float>(std::log1p(static_cast<double>(points) / volume));
  shape.mean_z = static_cast<float>(mean.z());
  return shape;
}

// Fills columns [column, column + kFeaturesPerScale) for one radius.
bool ComputeScale(const cloud::Points& points, double radius, int max_neighbours,
                  const CancelToken& cancel, int column, Eigen::MatrixXf& out) {
  const Support support = Voxelize(points, radius * kLeafPerRadius);
  if (cancel.Cancelled()) return false;
  const size_t voxels = support.centroids.size();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(voxels);
  for (size_t v = 0; v < voxels; ++v) {
    const auto& c = support.centroids[v];
    (*cloud)[v] = pcl::PointXYZ(c.x(), c.y(), c.z());
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> tree(false);
  tree.setInputCloud(cloud);
  if (cancel.Cancelled()) return false;

  std::vector<Shape> shapes(voxels);
  const int fallback = static_cast<int>(std::min<size_t>(kFallbackNeighbours, voxels));
  const bool finished = ParallelFor(voxels, [&](size_t begin, size_t end) {
    pcl::Indices neighbours;
    std::vector<float> distances;
    for (size_t v = begin; v < end; ++v) {
      if ((v - begin) % kCancelPollStride == 0 && cancel.Cancelled()) return false;
      const auto& query = (*cloud)[v];
      tree.radiusSearch(query, radius, neighbours, distances, max_neighbours);
      if (static_cast<int>(neighbours.size()) < kMinNeighbours) {
        tree.nearestKSearch(query, fallback, neighbours, distances);
      }
      shapes[v] = Describe(support.centroids, support.counts, neighbours, radius);
    }
    return true;
  });
  if (!finished) return false;

  for (size_t i = 0; i < points.size(); ++i) {
    const Shape& shape = shapes[support.voxel_of_point[i]];
    for (int f = 0; f < kFeaturesPerScale - 1; ++f) out(i, column + f) = shape.values[f];
    out(i, column + kFeaturesPerScale - 1) =
        static_cast<float>((points[i].z() - shape.mean_z) / radius);
  }
  return true;
}

// Height above the local ground, column extent and depth below the top,
// log(1 + metres).
void ComputeHeights(const cloud::Points& points, double cell, int column, Eigen::MatrixXf& out) {
  using Key2 = std::pair<int64_t, int64_t>;
  struct Hash {
    size_t operator()(const Key2& k) const { return CellKeyHash()(CellKey{k.first, k.second, 0}); }
  };
  std::unordered_map<Key2, int, Hash> index;
  std::vector<std::vector<float>> heights;
  std::vector<int> cell_of_point(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Key2 key{CellIndex(points[i].x(), cell), CellIndex(points[i].y(), cell)};
    auto [it, inserted] = index.try_emplace(key, static_cast<int>(heights.size()));
    if (inserted) heights.emplace_back();
    heights[it->second].push_back(points[i].z());
    cell_of_point[i] = it->second;
  }
  std::vector<float> floor(heights.size()), top(heights.size());
  for (size_t c = 0; c < heights.size(); ++c) {
    auto& z = heights[c];
    const size_t k = static_cast<size_t>(kGroundPercentile * static_cast<double>(z.size() - 1));
    std::nth_element(z.begin(), z.begin() + k, z.end());
    floor[c] = z[k];
    top[c] = *std::max_element(z.begin(), z.end());
  }
  std::vector<float> ground(heights.size());
  for (const auto& [key, c] : index) {
    float g = floor[c];
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        const auto it = index.find({key.first + dx, key.second + dy});
        if (it != index.end()) g = std::min(g, floor[it->second]);
      }
    }
    ground[c] = g;
  }
  const auto log_height = [](double h) { return static_cast<float>(std::log1p(std::max(0.0, h))); };
  for (size_t i = 0; i < points.size(); ++i) {
    const int c = cell_of_point[i];
    out(i, column) = log_height(points[i].z() - ground[c]);
    out(i, column + 1) = log_height(top[c] - ground[c]);
    out(i, column + 2) = log_height(top[c] - points[i].z());
  }
}

}  // namespace

absl::Status FeatureOptions::Validate() const {
  if (radii.empty()) return absl::InvalidArgumentError("radii: at least one radius is needed");
  for (size_t i = 0; i < radii.size(); ++i) {
    if (!(radii[i] >= 0.05 && radii[i] <= 20)) {
      return absl::InvalidArgumentError(
          absl::StrCat("radii[", i, "]: ", radii[i], " is outside [0.05, 20] m"));
    }
  }
  if (max_neighbours < kMinNeighbours || max_neighbours > 1000) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_neighbours: ", max_neighbours, " is outside [3, 1000]"));
  }
  if (!(ground_cell >= 0.1 && ground_cell <= 100)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ground_cell: ", ground_cell, " is outside [0.1, 100] m"));
  }
  return absl::OkStatus();
}

void ToProto(const FeatureOptions& options, v1::PointFeatureParams* message) {
  message->Clear();
  for (double r : options.radii) message->add_radii(r);
  message->set_max_neighbours(static_cast<uint32_t>(options.max_neighbours));
  message->set_ground_cell(options.ground_cell);
  message->set_version(kFeatureVersion);
}

absl::StatusOr<FeatureOptions> FromProto(const v1::PointFeatureParams& message) {
  if (message.version() != kFeatureVersion) {
    return absl::InvalidArgumentError(absl::StrCat(
        "features.version: ", message.version(), " is not the supported layout ", kFeatureVersion));
  }
  if (message.radii_size() > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("features.radii: ", message.radii_size(), " scales (at most 64)"));
  }
  FeatureOptions options;
  options.radii.assign(message.radii().begin(), message.radii().end());
  options.max_neighbours = static_cast<int>(std::min<uint32_t>(message.max_neighbours(), 1u << 20));
  options.ground_cell = message.ground_cell();
  if (absl::Status status = options.Validate(); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("features.", status.message()));
  }
  return options;
}

int FeatureDim(const FeatureOptions& options) {
  return static_cast<int>(options.radii.size()) * kFeaturesPerScale + kGlobalFeatures;
}

std::vector<std::string> FeatureNames(const FeatureOptions& options) {
  static const char* kScaleNames[kFeaturesPerScale] = {
      "linearity",    "planarity", "scattering", "verticality", "direction_z",    "omnivariance",
      "eigenentropy", "curvature", "spread",     "log_density", "vertical_offset"};
  std::vector<std::string> names;
  for (double r : options.radii) {
    for (const char* name : kScaleNames) names.push_back(absl::StrCat(name, "@", r));
  }
  names.insert(names.end(), {"height_above_ground", "column_extent", "below_column_top"});
  return names;
}

absl::StatusOr<Eigen::MatrixXf> ComputeFeatures(const cloud::Points& points,
                                                const FeatureOptions& options,
                                                const CancelToken& cancel) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("points[", i, "] is not finite"));
    }
  }
  Eigen::MatrixXf out(static_cast<Eigen::Index>(points.size()), FeatureDim(options));
  if (points.empty()) return out;
  for (size_t s = 0; s < options.radii.size(); ++s) {
    const int column = static_cast<int>(s) * kFeaturesPerScale;
    if (!ComputeScale(points, options.radii[s], options.max_neighbours, cancel, column, out)) {
      return absl::CancelledError("feature computation cancelled");
    }
  }
  if (cancel.Cancelled()) return absl::CancelledError("feature computation cancelled");
  ComputeHeights(points, options.ground_cell,
                 static_cast<int>(options.radii.size()) * kFeaturesPerScale, out);
  // Extreme coordinates (|x| near FLT_MAX) can overflow a difference.
  out = out.unaryExpr([](float v) { return std::isfinite(v) ? v : 0.0f; });
  return out;
}

}  // namespace percept::features
