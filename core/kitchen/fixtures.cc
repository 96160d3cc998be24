#include "core/kitchen/fixtures.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <optional>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/rmsac.h>
#include <pcl/sample_consensus/sac_model_circle3d.h>
#include <pcl/sample_consensus/sac_model_line.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

namespace percept::kitchen {
namespace {

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

struct Candidate {
  DetectedFixture fixture;
  bool ok = false;
};

// RMSAC then refinement on a model; returns inliers and coefficients.
template <typename Model>
bool Fit(const std::shared_ptr<Model>& model, double threshold, int pretest_points,
         Eigen::VectorXf* coefficients, pcl::Indices* inliers) {
  pcl::RandomizedMEstimatorSampleConsensus<pcl::PointXYZ> rmsac(model, threshold);
  rmsac.setMaxIterations(200);
  // RMSAC's T(d,d) pretest with d = pretest_points (FixtureOptions).
  if (pretest_points > 0) {
    const double n = static_cast<double>(std::max<size_t>(model->getIndices()->size(), 1));
    rmsac.setFractionNrPretest(100.0 * pretest_points / n);
  }
  if (!rmsac.computeModel()) return false;
  Eigen::VectorXf raw;
  rmsac.getModelCoefficients(raw);
  rmsac.getInliers(*inliers);
  if (inliers->size() < 3) return false;
  model->optimizeModelCoefficients(*inliers, raw, *coefficients);
  model->selectWithinDistance(*coefficients, threshold, *inliers);
  return true;
}

double MeanDistance(const std::vector<double>& d) {
  double s = 0;
  for (double x : d) s += std::abs(x);
  return d.empty() ? 1e9 : s / static_cast<double>(d.size());
}

Candidate TryHandle(const PclCloud::Ptr& cluster, const FixtureOptions& o) {
  Candidate c;
  auto model = std::make_shared<pcl::SampleConsensusModelLine<pcl::PointXYZ>>(cluster);
  Eigen::VectorXf k;
  pcl::Indices inliers;
  if (!Fit(model, o.line_distance, o.pretest_points, &k, &inliers)) return c;
  if (inliers.size() < o.min_inlier_share * static_cast<double>(cluster->size())) return c;
  const Eigen::Vector3f p0 = k.head<3>(), dir = k.segment<3>(3).normalized();
  float lo = 1e9f, hi = -1e9f;
  for (auto i : inliers) {
    const float t = dir.dot((*cluster)[i].getVector3fMap() - p0);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  const float length = hi - lo;
  if (length < o.min_handle_length || length > o.max_handle_length) return c;
  std::vector<double> d;
  model->getDistancesToModel(k, d);
  c.fixture.kind = DetectedFixture::Kind::kHandle;
  c.fixture.position = p0 + dir * (lo + hi) / 2;
  c.fixture.axis = dir;
  c.fixture.size = length;
  c.fixture.error = MeanDistance(d);
  c.ok = true;
  return c;
}

// A knob: the circle of its outline, fitted to the cluster projected onto
// the face (its front disc and visible side seen along the normal).
Candidate TryKnob(const PclCloud::Ptr& cluster, const RegionGeometry& g,
                  const Eigen::Vector3f& normal, const FixtureOptions& o) {
  Candidate c;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& p : *cluster) mean += p.getVector3fMap();
  mean /= static_cast<float>(cluster->size());
  const float offset = normal.dot(mean);
  // Outline (the cluster's boundary seen along the normal): the farthest
  // projected point from the centre in each of 24 angular sectors.
  const Eigen::Vector3f centre = mean;
  constexpr int kSectors = 24;
  std::vector<int> far(kSectors, -1);
  std::vector<float> far_r(kSectors, 0);
  std::vector<Eigen::Vector3f> projected;
  for (const auto& p : *cluster) {
    const Eigen::Vector3f q =
        p.getVector3fMap() - normal * (normal.dot(p.getVector3fMap()) - offset);
    const Eigen::Vector3f d = q - centre;
    const float angle = std::atan2(g.v.dot(d), g.u.dot(d));
    const int sector =
        std::clamp(static_cast<int>((angle + M_PI) / (2 * M_PI) * kSectors), 0, kSectors - 1);
    if (d.norm() > far_r[sector]) {
      far_r[sector] = d.norm();
      far[sector] = static_cast<int>(projected.size());
    }
    projected.push_back(q);
  }
  // In centimetres about the centre: PCL's circle model rejects samples
  // whose squared cross product is below 1e-5, i.e. any knob-sized
  // triangle in metres.
  constexpr float kScale = 100;
  auto outline = std::make_shared<PclCloud>();
  for (int k : far) {
    if (k < 0) continue;
    const Eigen::Vector3f q = (projected[k] - centre) * kScale;
    outline->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
  }
  if (outline->size() < kSectors / 2) return c;
  auto model = std::make_shared<pcl::SampleConsensusModelCircle3D<pcl::PointXYZ>>(outline);
  model->setRadiusLimits(o.min_knob_radius * kScale, o.max_knob_radius * kScale);
  Eigen::VectorXf k;
  pcl::Indices inliers;
  if (!Fit(model, o.circle_distance * kScale, o.pretest_points, &k, &inliers)) return c;
  if (inliers.size() < o.min_inlier_share * static_cast<double>(outline->size())) return c;
  const float r = k[3] / kScale;
  if (r < o.min_knob_radius || r > o.max_knob_radius) return c;
  std::vector<double> d;
  model->getDistancesToModel(k, d);
  c.fixture.kind = DetectedFixture::Kind::kKnob;
  c.fixture.position = centre + k.head<3>() / kScale;
  c.fixture.axis = normal;
  c.fixture.size = 2 * r;
  c.fixture.error = MeanDistance(d) / kScale;
  c.ok = true;
  return c;
}

// The coordinate along `across` of the best line along `along` through
// `evidence`: the line's direction is given (the face's axes), so the model
// has one parameter and the maximum-consensus line (most points within
// line_distance) is found exhaustively over the sorted coordinates - what
// RMSAC with PCL's parallel-line model estimates by sampling (that model
// stalled in RMSAC's computeModel on these small sets) - then refined to its
// inliers' mean. Nullopt with fewer than min_points inliers.
std::optional<float> OrientedLine(const std::vector<Eigen::Vector3f>& evidence,
                                  const Eigen::Vector3f& across, const RectangleOptions& o) {
  if (static_cast<int>(evidence.size()) < o.min_points) return std::nullopt;
  std::vector<float> c;
  c.reserve(evidence.size());
  for (const auto& p : evidence) c.push_back(across.dot(p));
  std::sort(c.begin(), c.end());
  const float width = static_cast<float>(2 * o.line_distance);
  size_t best_lo = 0, best_hi = 0, hi = 0;
  for (size_t lo = 0; lo < c.size(); ++lo) {
    while (hi < c.size() && c[hi] - c[lo] <= width) ++hi;
    if (hi - lo > best_hi - best_lo) {
      best_lo = lo;
      best_hi = hi;
    }
  }
  if (static_cast<int>(best_hi - best_lo) < o.min_points) return std::nullopt;
  double sum = 0;
  for (size_t k = best_lo; k < best_hi; ++k) sum += c[k];
  return static_cast<float>(sum / static_cast<double>(best_hi - best_lo));
}

}  // namespace

RegionGeometry FaceRectangle(const cloud::Points& points, const std::vector<uint32_t>& off_plane,
                             const Region& face, const RegionGeometry& g,
                             const RectangleOptions& o) {
  RegionGeometry out = g;
  const Eigen::Vector3f n = face.normal;
  // Sides: 0 left (u_min), 1 right (u_max), 2 bottom (v_min), 3 top (v_max).
  std::array<std::vector<Eigen::Vector3f>, 4> gap, own;
  const float band = static_cast<float>(o.band);
  for (uint32_t i : off_plane) {
    const Eigen::Vector3f& p = points[i];
    const float behind = -(n.dot(p) + face.d);
    if (behind < o.stopper_min || behind > o.stopper_depth) continue;
    const float a = g.u.dot(p), b = g.v.dot(p);
    const bool in_v = b > g.v_min && b<g.v_max, in_u = a> g.u_min && a < g.u_max;
    if (in_v && a < g.u_min + band / 2 && a > g.u_min - band) gap[0].push_back(p);
    if (in_v && a > g.u_max - band / 2 && a < g.u_max + band) gap[1].push_back(p);
    if (in_u && b < g.v_min + band / 2 && b > g.v_min - band) gap[2].push_back(p);
    if (in_u && b > g.v_max - band / 2 && b < g.v_max + band) gap[3].push_back(p);
  }
  const float mid_a = (g.u_min + g.u_max) / 2, mid_b = (g.v_min + g.v_max) / 2;
  for (uint32_t i : face.boundary) {
    const Eigen::Vector3f& p = points[i];
    const float a = g.u.dot(p), b = g.v.dot(p);
    const float da = std::min(a - g.u_min, g.u_max - a), db = std::min(b - g.v_min, g.v_max - b);
    // Only the outer own_share of the face on each side: the boundary
    // around a hole in the face's middle (a handle bar's shadow seen from
    // below) is no edge.
    if (da < db ? da > o.own_share * g.Width() : db > o.own_share * g.Height()) continue;
    if (da < db) {
      own[a < mid_a ? 0 : 1].push_back(p);
    } else {
      own[b < mid_b ? 2 : 3].push_back(p);
    }
  }
  std::array<float*, 4> side = {&out.u_min, &out.u_max, &out.v_min, &out.v_max};
  for (int s = 0; s < 4; ++s) {
    const bool vertical_edge = s < 2;
    const Eigen::Vector3f across = vertical_edge ? g.u : g.v;
    std::optional<float> at = OrientedLine(gap[s], across, o);
    if (!at) at = OrientedLine(own[s], across, o);
    if (at) *side[s] = *at;
  }
  // A degenerate fit keeps the robust extents.
  if (!(out.u_max - out.u_min > 0.5f * g.Width()) || !(out.v_max - out.v_min > 0.5f * g.Height()))
    return g;
  return out;
}

absl::Status FixtureOptions::Validate() const {
  if (!(min_offset >= 0 && min_offset < max_offset))
    return absl::InvalidArgumentError("fixture min_offset: needs 0 <= min_offset < max_offset");
  if (!(margin >= 0 && edge_inset >= 0))
    return absl::InvalidArgumentError("fixture margin/edge_inset: must be >= 0");
  if (!(cluster_tolerance > 0))
    return absl::InvalidArgumentError("fixture cluster_tolerance: must be > 0");
  if (min_points < 3 || max_points < min_points)
    return absl::InvalidArgumentError("fixture min_points: needs 3 <= min_points <= max_points");
  if (!(line_distance > 0 && circle_distance > 0))
    return absl::InvalidArgumentError("fixture line_distance/circle_distance: must be > 0");
  if (!(min_handle_length > 0 && min_handle_length < max_handle_length))
    return absl::InvalidArgumentError("fixture min_handle_length: needs 0 < min < max");
  if (!(min_knob_radius > 0 && min_knob_radius < max_knob_radius))
    return absl::InvalidArgumentError("fixture min_knob_radius: needs 0 < min < max");
  if (pretest_points < 0) return absl::InvalidArgumentError("fixture pretest_points: must be >= 0");
  if (!(max_handle_span > 0))
    return absl::InvalidArgumentError("fixture max_handle_span: must be > 0");
  if (!(min_inlier_share > 0 && min_inlier_share <= 1))
    return absl::InvalidArgumentError("fixture min_inlier_share: must be in (0, 1]");
  return absl::OkStatus();
}

std::vector<uint32_t> OffPlanePoints(const cloud::Points& points,
                                     const PlaneDecomposition& planes) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < points.size() && i < planes.plane_of_point.size(); ++i) {
    if (planes.plane_of_point[i] < 0 && points[i].allFinite())
      out.push_back(static_cast<uint32_t>(i));
  }
  return out;
}

std::vector<DetectedFixture> FindFixtures(const cloud::Points& points,
                                          const std::vector<uint32_t>& off_plane,
                                          const Region& face, const RegionGeometry& g,
                                          int region_index, const FixtureOptions& o) {
  std::vector<DetectedFixture> out;
  const Eigen::Vector3f n = face.normal;
  auto candidates = std::make_shared<PclCloud>();
  std::vector<uint32_t> index;
  for (uint32_t i : off_plane) {
    const Eigen::Vector3f& p = points[i];
    const float offset = n.dot(p) + face.d;
    if (offset < o.min_offset || offset > o.max_offset) continue;
    const float a = g.u.dot(p), b = g.v.dot(p);
    if (a < g.u_min - o.margin || a > g.u_max + o.margin || b < g.v_min - o.margin ||
        b > g.v_max + o.margin)
      continue;
    candidates->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    index.push_back(i);
  }
  if (static_cast<int>(candidates->size()) < o.min_points) return out;
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(candidates);
  std::vector<pcl::PointIndices> clusters;
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(o.cluster_tolerance);
  ec.setMinClusterSize(o.min_points);
  ec.setMaxClusterSize(200000);
  ec.setSearchMethod(tree);
  ec.setInputCloud(candidates);
  ec.extract(clusters);
  for (const auto& cluster : clusters) {
    if (static_cast<int>(cluster.indices.size()) > o.max_points) continue;
    auto c = std::make_shared<PclCloud>();
    float a0 = 1e9f, a1 = -1e9f, b0 = 1e9f, b1 = -1e9f;
    for (auto i : cluster.indices) {
      const auto& p = (*candidates)[i];
      c->push_back(p);
      const float a = g.u.dot(p.getVector3fMap()), b = g.v.dot(p.getVector3fMap());
      a0 = std::min(a0, a);
      a1 = std::max(a1, a);
      b0 = std::min(b0, b);
      b1 = std::max(b1, b);
    }
    // A fixture's centre lies inside its face, off the edges (what lines the
    // edges - the floor before a plinth, a neighbour's edge - is not one).
    const float ca = (a0 + a1) / 2, cb = (b0 + b1) / 2;
    if (ca < g.u_min + o.edge_inset || ca > g.u_max - o.edge_inset || cb < g.v_min + o.edge_inset ||
        cb > g.v_max - o.edge_inset)
      continue;
    // Size gates before any model fitting.
    const double major = std::max(a1 - a0, b1 - b0);
    Candidate handle, knob;
    if (major >= 0.8 * o.min_handle_length && major <= 1.2 * o.max_handle_length)
      handle = TryHandle(c, o);
    if (major <= 3 * o.max_knob_radius) knob = TryKnob(c, g, n, o);
    // A bar as long as the face is across it is an edge in front of the
    // face (a counter's lip above a door), not a handle.
    if (handle.ok) {
      const Eigen::Vector3f& axis = handle.fixture.axis;
      const double extent =
          std::abs(axis.dot(g.u)) * g.Width() + std::abs(axis.dot(g.v)) * g.Height();
      if (handle.fixture.size > o.max_handle_span * extent) handle.ok = false;
    }
    std::optional<DetectedFixture> best;
    if (handle.ok && (!knob.ok || handle.fixture.error <= knob.fixture.error))
      best = handle.fixture;
    if (knob.ok && (!handle.ok || knob.fixture.error < handle.fixture.error)) best = knob.fixture;
    if (!best) continue;
    best->region = region_index;
    for (auto i : cluster.indices) best->points.push_back(index[i]);
    out.push_back(*std::move(best));
  }
  return out;
}

FixtureSummary SummarizeFixtures(const RegionGeometry& g, const Eigen::Vector3f& normal,
                                 const std::vector<DetectedFixture>& fixtures,
                                 double no_fixture_distance) {
  FixtureSummary s;
  s.min_distance = no_fixture_distance;
  const Eigen::Vector3f centre = g.At((g.u_min + g.u_max) / 2, (g.v_min + g.v_max) / 2);
  for (const auto& x : fixtures) {
    const bool handle = x.kind == DetectedFixture::Kind::kHandle;
    (handle ? s.handles : s.knobs)++;
    if (handle) {
      s.horizontal_handles += std::abs(x.axis.dot(g.u)) > std::abs(x.axis.dot(g.v));
      s.longest_handle = std::max(s.longest_handle, static_cast<double>(x.size));
    }
    const Eigen::Vector3f d = x.position - centre;
    const Eigen::Vector3f in_plane = d - normal * normal.dot(d);
    s.min_distance = std::min(s.min_distance, static_cast<double>(in_plane.norm()));
  }
  return s;
}

}  // namespace percept::kitchen
