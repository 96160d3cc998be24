#include "core/completion/matching.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>

#include <Eigen/Cholesky>

#include "core/base/parallel.h"
#include "core/completion/cycle.h"

#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

namespace percept::completion {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Cloud::Ptr Voxelized(const cloud::Points& points, double voxel) {
  auto raw = std::make_shared<Cloud>();
  for (const auto& p : points) raw->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  auto out = std::make_shared<Cloud>();
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(raw);
  const float leaf = static_cast<float>(voxel);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.filter(*out);
  return out->empty() ? raw : out;
}

constexpr double kAutoInlierSpacings = 1.5;
// Cosine of 10 degrees: box normals this close are parallel.
constexpr float kParallel = 0.985f;
// An entity's box edge under this share of the reference's is occluded.
constexpr float kShorter = 0.9f;

// Median nearest-neighbour distance in `cloud` (over up to 1000 points).
double MedianSpacing(const pcl::KdTreeFLANN<pcl::PointXYZ>& tree, const Cloud& cloud) {
  const size_t stride = std::max<size_t>(1, cloud.size() / 1000);
  std::vector<float> spacing;
  pcl::Indices index(2);
  std::vector<float> squared(2);
  for (size_t i = 0; i < cloud.size(); i += stride) {
    if (tree.nearestKSearch(cloud[i], 2, index, squared) == 2) spacing.push_back(squared[1]);
  }
  if (spacing.empty()) return 0;
  std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
  return std::sqrt(static_cast<double>(spacing[spacing.size() / 2]));
}

// The 24 rotations that map a box frame's axes onto its axes (signed
// permutations of determinant 1), the 8 that keep the plane of the two
// longest axes first: which of two near-equal edges is longer, and which
// plane of an entity is largest (a window's back or a reveal seen
// obliquely), are not reliable.
std::vector<Eigen::Matrix3f> BoxSymmetries() {
  std::vector<Eigen::Matrix3f> keep, other;
  const int perms[6][3] = {{0, 1, 2}, {1, 0, 2}, {0, 2, 1}, {2, 1, 0}, {1, 2, 0}, {2, 0, 1}};
  for (const auto& perm : perms) {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3f r = Eigen::Matrix3f::Zero();
      for (int k = 0; k < 3; ++k) r(k, perm[k]) = (signs >> k) & 1 ? -1.0f : 1.0f;
      if (r.determinant() < 0) continue;
      (perm[2] == 2 ? keep : other).push_back(r);
    }
  }
  keep.insert(keep.end(), other.begin(), other.end());
  return keep;
}

}  // namespace

struct MatchTarget::Impl {
  MatchOptions options;
  OrientedBox box;
  Cloud::Ptr cloud, fine;  // Voxelized at voxel and at voxel / 3.
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr fine_search;  // Of `fine`, for ICP and the normals.
  std::vector<Eigen::Vector3f> fine_normals;  // Per point of `fine` (PCA of 12 neighbours).
  std::vector<float> depth_profile;           // Of `cloud` along the box normal, 1 cm bins.
  float depth_low = 0;                        // Depth of bin 0, metres.

  // Inlier share and rms of `source` moved by `t`.
  std::pair<double, double> Score(const Cloud& source, const Eigen::Isometry3f& t) const {
    pcl::Indices index(1);
    std::vector<float> distance(1);
    const double limit = options.inlier_distance * options.inlier_distance;
    size_t inliers = 0;
    double sum = 0;
    for (const auto& p : source) {
      const Eigen::Vector3f q = t * p.getVector3fMap();
      if (tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, distance) < 1) continue;
      if (distance[0] <= limit) {
        ++inliers;
        sum += distance[0];
      }
    }
    const double share = source.empty() ? 0 : static_cast<double>(inliers) / source.size();
    return {share, inliers ? std::sqrt(sum / inliers) : 0};
  }

  // Share of the reference's points within the inlier distance of
  // `source` (searched by `source_tree`) once moved by `t`: how much of the
  // reference the entity explains. A planar part (a window's curtain)
  // keeps its inliers when the entity slides along it; this share does not.
  double Coverage(const pcl::KdTreeFLANN<pcl::PointXYZ>& source_tree, const Eigen::Isometry3f& t,
                  size_t stride = 1) const {
    pcl::Indices index(1);
    std::vector<float> distance(1);
    const double limit = options.inlier_distance * options.inlier_distance;
    const Eigen::Isometry3f back = t.inverse();
    size_t covered = 0, tried = 0;
    for (size_t i = 0; i < cloud->size(); i += stride, ++tried) {
      const Eigen::Vector3f q = back * (*cloud)[i].getVector3fMap();
      if (source_tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, distance) > 0 &&
          distance[0] <= limit)
        ++covered;
    }
    return tried ? static_cast<double>(covered) / tried : 0;
  }

  // Depth offset along the box normal that lays the profile of `source`
  // moved by `t` onto the reference's (the shift of the best
  // cross-correlation of the two 1 cm histograms, within half the deeper
  // extent); 0 when either is empty.
  float DepthShift(const Cloud& source, const Eigen::Isometry3f& t) const {
    const Eigen::Vector3f normal = box.frame.linear().col(2);
    std::vector<float> depths;
    for (const auto& p : source) depths.push_back(normal.dot(t * p.getVector3fMap()));
    if (depths.empty() || depth_profile.empty()) return 0;
    const float low = *std::min_element(depths.begin(), depths.end());
    const std::vector<float> profile = Profile(depths, low);
    const int reach = static_cast<int>(std::max(profile.size(), depth_profile.size()) / 2) + 1;
    // profile[i] at depth low + i cm lands on depth_profile[j], j = i + k + base.
    const int base = static_cast<int>(std::lround((low - depth_low) / kBin));
    double best = -1;
    int best_k = 0;
    for (int k = -reach; k <= reach; ++k) {
      double sum = 0;
      for (size_t i = 0; i < profile.size(); ++i) {
        const int j = static_cast<int>(i) + base + k;
        if (j >= 0 && j < static_cast<int>(depth_profile.size()))
          sum += profile[i] * depth_profile[j];
      }
      if (sum > best + 1e-12 || (std::abs(sum - best) <= 1e-12 && std::abs(k) < std::abs(best_k)))
        best = sum, best_k = k;
    }
    return best_k * kBin + (base * kBin - (low - depth_low));
  }

  // A depth histogram in 1 cm bins from `low`, normalized to unit sum and
  // smoothed over three bins (range noise).
  static std::vector<float> Profile(const std::vector<float>& depths, float low) {
    float high = low;
    for (float d : depths) high = std::max(high, d);
    std::vector<float> bins(static_cast<size_t>((high - low) / kBin) + 3, 0.0f);
    for (float d : depths) bins[static_cast<size_t>((d - low) / kBin) + 1] += 1;
    std::vector<float> smooth(bins.size(), 0.0f);
    for (size_t i = 0; i < bins.size(); ++i) {
      smooth[i] = bins[i] * 0.5f +
                  0.25f * ((i > 0 ? bins[i - 1] : 0) + (i + 1 < bins.size() ? bins[i + 1] : 0));
    }
    const float total = std::accumulate(smooth.begin(), smooth.end(), 0.0f);
    for (float& v : smooth) v /= total;
    return smooth;
  }
  static constexpr float kBin = 0.01f;

  // The start poses of Align, before their depth shift (DepthShift).
  std::vector<Eigen::Isometry3f> Starts(const OrientedBox& entity) const {
    std::vector<Eigen::Isometry3f> starts;
    const Eigen::Vector3f half_ref = box.size / 2;
    // Boxes whose planes are parallel (the entities of one sub-class, whose
    // box planes Complete chose by class consensus) need only the 8
    // rotations that keep the plane; otherwise all 24.
    const bool parallel =
        std::abs(box.frame.linear().col(2).dot(entity.frame.linear().col(2))) > kParallel;
    const std::vector<Eigen::Matrix3f> rotations = BoxSymmetries();
    for (size_t r = 0; r < (parallel ? 8 : rotations.size()); ++r) {
      const Eigen::Matrix3f& s = rotations[r];
      const Eigen::Vector3f half = (s * entity.size).cwiseAbs() / 2;  // Entity extents, ref axes.
      // A side anchor only along an axis where the entity is shorter (occluded).
      const int r0 = half[0] < kShorter * half_ref[0] ? 1 : 0;
      const int r1 = half[1] < kShorter * half_ref[1] ? 1 : 0;
      for (int a0 = -r0; a0 <= r0; ++a0) {
        for (int a1 = -r1; a1 <= r1; ++a1) {
          const Eigen::Vector3f shift(a0 * (half_ref[0] - half[0]), a1 * (half_ref[1] - half[1]),
                                      0);
          Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
          t.linear() = box.frame.linear() * s * entity.frame.linear().transpose();
          t.translation() = box.frame * shift - t.linear() * entity.frame.translation();
          starts.push_back(t);
        }
      }
    }
    return starts;
  }
};

namespace {

// Point-to-plane ICP of `source` onto the target's fine cloud from `t`:
// per iteration, every source point within `max_distance` of its nearest
// target point adds the residual along that point's normal; the linearized
// least-squares step (about the target box centre, so that rotation and
// translation are decoupled) moves the entity. With `rotate` false only
// the translation moves. PCL's point-to-plane estimators solve the full
// pose only; this is the same least-squares step with the rotation
// optionally locked. A step is a function of the pose alone, so once a
// pose repeats (correspondences flipping between two sets) the pose after
// the last iteration is known (cycle.h).
Eigen::Isometry3f PointToPlane(const MatchTarget::Impl& m, const Cloud& source, Eigen::Isometry3f t,
                               double max_distance, int iterations, bool rotate) {
  const Eigen::Vector3f centre = m.box.frame.translation();
  const float limit = static_cast<float>(max_distance * max_distance);
  pcl::Indices index(1);
  std::vector<float> distance(1);
  StateCycle<Eigen::Isometry3f> states;
  for (int it = 0; it < iterations; ++it) {
    if (states.Add(t)) return states.StateAt(iterations);
    Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    int used = 0;
    for (const auto& p : source) {
      const Eigen::Vector3f q = t * p.getVector3fMap();
      if (m.fine_search->nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, distance) <
              1 ||
          distance[0] > limit)
        continue;
      const Eigen::Vector3f& n = m.fine_normals[index[0]];
      const double r = n.dot(q - (*m.fine)[index[0]].getVector3fMap());
      Eigen::Matrix<double, 6, 1> j;
      j << (q - centre).cross(n).cast<double>(), n.cast<double>();
      a += j * j.transpose();
      b += j * r;
      ++used;
    }
    if (used < 6) break;
    Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
    if (rotate) {
      // A little damping keeps directions that no plane constrains still.
      a.diagonal().array() += 1e-6 * a.trace();
      x = -a.ldlt().solve(b);
    } else {
      Eigen::Matrix3d at = a.bottomRightCorner<3, 3>();
      at.diagonal().array() += 1e-6 * at.trace();
      x.tail<3>() = -at.ldlt().solve(b.tail<3>());
    }
    if (!x.allFinite()) break;
    Eigen::Isometry3f step = Eigen::Isometry3f::Identity();
    const Eigen::Vector3f omega = x.head<3>().cast<float>();
    if (omega.norm() > 0)
      step.linear() = Eigen::AngleAxisf(omega.norm(), omega.normalized()).matrix();
    step.translation() = centre - step.linear() * centre + x.tail<3>().cast<float>();
    t = step * t;
    if (x.tail<3>().norm() < 1e-4 && omega.norm() < 1e-4) break;
  }
  return t;
}

// The fine stages of the refinement: the full pose with correspondences up
// to twice and then once fine_distance.
Eigen::Isometry3f FineStages(const MatchTarget::Impl& m, const Cloud& source, Eigen::Isometry3f t) {
  t = PointToPlane(m, source, t, 2 * m.options.fine_distance, m.options.iterations,
                   m.options.fine_rotation != 0);
  return PointToPlane(m, source, t, m.options.fine_distance, m.options.iterations,
                      m.options.fine_rotation != 0);
}

}  // namespace

MatchTarget::MatchTarget(const cloud::Points& reference, const OrientedBox& box,
                         const MatchOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->box = box;
  impl_->cloud = Voxelized(reference, options.voxel);
  impl_->tree.setInputCloud(impl_->cloud);
  const double spacing = MedianSpacing(impl_->tree, *impl_->cloud);
  if (!(options.inlier_distance > 0)) {
    impl_->options.inlier_distance = std::max(0.02, kAutoInlierSpacings * spacing);
  }
  impl_->options.max_distance = std::max(options.max_distance, 2 * impl_->options.inlier_distance);
  impl_->fine = Voxelized(reference, options.voxel / 3);
  impl_->fine_search = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  impl_->fine_search->setInputCloud(impl_->fine);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimate;
  estimate.setInputCloud(impl_->fine);
  estimate.setSearchMethod(impl_->fine_search);
  estimate.setKSearch(std::min<int>(12, static_cast<int>(impl_->fine->size())));
  pcl::PointCloud<pcl::Normal> normals;
  if (impl_->fine->size() >= 3) estimate.compute(normals);
  impl_->fine_normals.assign(impl_->fine->size(), Eigen::Vector3f::Zero());
  for (size_t i = 0; i < normals.size(); ++i) {
    const Eigen::Vector3f n = normals[i].getNormalVector3fMap();
    if (n.allFinite()) impl_->fine_normals[i] = n;
  }
  const Eigen::Vector3f normal = box.frame.linear().col(2);
  std::vector<float> depths;
  for (const auto& p : *impl_->cloud) depths.push_back(normal.dot(p.getVector3fMap()));
  if (!depths.empty()) {
    impl_->depth_low = *std::min_element(depths.begin(), depths.end());
    impl_->depth_profile = Impl::Profile(depths, impl_->depth_low);
  }
}

MatchTarget::~MatchTarget() = default;
MatchTarget::MatchTarget(MatchTarget&&) noexcept = default;

Match MatchTarget::Align(const cloud::Points& entity, const OrientedBox& box) const {
  return Candidates(entity, box).front();
}

std::vector<Match> MatchTarget::Candidates(const cloud::Points& entity,
                                           const OrientedBox& box) const {
  const Impl& m = *impl_;
  const Cloud::Ptr source = Voxelized(entity, m.options.voxel);
  const Cloud::Ptr fine_source = Voxelized(entity, m.options.voxel / 3);
  pcl::KdTreeFLANN<pcl::PointXYZ> source_tree;
  source_tree.setInputCloud(source);
  // A pose's score: its inlier share plus the share of the reference it
  // covers (both in [0, 1]).
  const auto prior = [&](const Eigen::Isometry3f& t) {
    return m.options.rotation_prior * Eigen::AngleAxisf(t.linear()).angle() / std::numbers::pi;
  };
  const auto score = [&](const Eigen::Isometry3f& t) {
    const auto [share, rms] = m.Score(*source, t);
    return std::make_tuple(share + m.Coverage(source_tree, t) - prior(t), share, rms);
  };
  // Starts are ranked on at most ~200 points of either cloud.
  Cloud sparse;
  const size_t stride = std::max<size_t>(1, source->size() / 200);
  for (size_t i = 0; i < source->size(); i += stride) sparse.push_back((*source)[i]);
  const size_t ref_stride = std::max<size_t>(1, m.cloud->size() / 200);
  const std::vector<Eigen::Isometry3f> starts = m.Starts(box);
  std::vector<std::pair<double, Eigen::Isometry3f>> scored(starts.size());
  ForEachIndex(starts.size(), [&](size_t i) {
    Eigen::Isometry3f start = starts[i];
    const float depth = m.DepthShift(*source, start);
    start.translation() += depth * m.box.frame.linear().col(2);
    scored[i] = {
        m.Score(sparse, start).first + m.Coverage(source_tree, start, ref_stride) - prior(start),
        start};
  });
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  scored.resize(std::min<size_t>(scored.size(), std::max(1, m.options.refined_starts)));

  std::vector<std::pair<double, Match>> refined(scored.size());
  ForEachIndex(scored.size(), [&](size_t i) {
    const Eigen::Isometry3f& start = scored[i].second;
    Eigen::Isometry3f t =
        PointToPlane(m, *source, start, m.options.max_distance, m.options.iterations, false);
    t = FineStages(m, *fine_source, t);
    auto [refined_score, share, rms] = score(t);
    // The score's resolution is the inlier distance; ICP is finer, so its
    // pose stays unless the score falls clearly.
    const double start_full = std::get<0>(score(start));
    if (refined_score < start_full - 0.05) {
      t = start;
      std::tie(refined_score, share, rms) = score(t);
    }
    refined[i] = {refined_score, Match{t, share, rms}};
  });
  std::stable_sort(refined.begin(), refined.end(), [](const auto& a, const auto& b) {
    return a.first > b.first + 1e-9 ||
           (std::abs(a.first - b.first) <= 1e-9 && a.second.rms < b.second.rms);
  });
  std::vector<Match> out;
  for (const auto& [refined_score, match] : refined) out.push_back(match);
  if (out.empty()) out.emplace_back();
  return out;
}

Match MatchTarget::Refine(const cloud::Points& entity,
                          const Eigen::Isometry3f& entity_to_reference) const {
  const Impl& m = *impl_;
  const Cloud::Ptr source = Voxelized(entity, m.options.voxel);
  const Eigen::Isometry3f t =
      FineStages(m, *Voxelized(entity, m.options.voxel / 3), entity_to_reference);
  const auto [share, rms] = m.Score(*source, t);
  return {t, share, rms};
}

double MatchTarget::MaxInlierShare(const cloud::Points& entity) const {
  const Impl& m = *impl_;
  const Cloud::Ptr source = Voxelized(entity, m.options.voxel);
  if (source->empty()) return 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : *m.cloud) centroid += p.getVector3fMap().cast<double>();
  centroid /= static_cast<double>(std::max<size_t>(1, m.cloud->size()));
  double radius = 0;
  for (const auto& p : *m.cloud)
    radius = std::max(radius, (p.getVector3fMap().cast<double>() - centroid).norm());
  const double ball = radius + m.options.inlier_distance + 1e-3;
  const double cell = 2 * ball * 1.01;
  std::map<std::array<int64_t, 3>, size_t> cells;
  for (const auto& p : *source) {
    const Eigen::Vector3d q = p.getVector3fMap().cast<double>() / cell;
    ++cells[{static_cast<int64_t>(std::floor(q.x())), static_cast<int64_t>(std::floor(q.y())),
             static_cast<int64_t>(std::floor(q.z()))}];
  }
  size_t most = 0;
  for (const auto& [key, count] : cells) {
    // Every 2 x 2 x 2 block that holds this cell, by its lowest corner.
    for (int corner = 0; corner < 8; ++corner) {
      const std::array<int64_t, 3> low = {key[0] - (corner & 1), key[1] - ((corner >> 1) & 1),
                                          key[2] - ((corner >> 2) & 1)};
      size_t sum = 0;
      for (int k = 0; k < 8; ++k) {
        const auto it =
            cells.find({low[0] + (k & 1), low[1] + ((k >> 1) & 1), low[2] + ((k >> 2) & 1)});
        if (it != cells.end()) sum += it->second;
      }
      most = std::max(most, sum);
    }
  }
  return static_cast<double>(most) / static_cast<double>(source->size());
}

namespace {

// Up to kUnionMembers of the members marked in `among`, nearest to member
// `e` by box centre: the target a member is registered onto (neighbours are
// seen from similar angles, and the cost stays linear in the sub-class).
constexpr size_t kUnionMembers = 4;
std::vector<size_t> Nearest(const std::vector<OrientedBox>& boxes, size_t e,
                            const std::vector<bool>& among) {
  std::vector<std::pair<float, size_t>> near;
  for (size_t f = 0; f < boxes.size(); ++f) {
    if (among[f] && f != e) {
      near.emplace_back((boxes[f].frame.translation() - boxes[e].frame.translation()).squaredNorm(),
                        f);
    }
  }
  std::sort(near.begin(), near.end());
  std::vector<size_t> out;
  for (size_t i = 0; i < std::min(near.size(), kUnionMembers); ++i) out.push_back(near[i].second);
  return out;
}

cloud::Points Union(const std::vector<cloud::Points>& members, const std::vector<Match>& poses,
                    const std::vector<size_t>& which) {
  cloud::Points out;
  for (size_t f : which) {
    for (const auto& p : members[f]) out.push_back(poses[f].entity_to_reference * p);
  }
  return out;
}

}  // namespace

std::vector<Match> RegisterMembers(const std::vector<cloud::Points>& members,
                                   const std::vector<OrientedBox>& boxes,
                                   const MatchOptions& options) {
  const size_t n = members.size();
  std::vector<Match> poses(n);
  if (n < 2) return poses;
  const OrientedBox& frame = boxes.front();
  std::vector<bool> placed(n, false);
  placed[0] = true;
  for (size_t step = 1; step < n; ++step) {
    // The unplaced member nearest to a placed one (box centres, world).
    size_t next = 0;
    float nearest = INFINITY;
    for (size_t e = 0; e < n; ++e) {
      if (placed[e]) continue;
      for (size_t f = 0; f < n; ++f) {
        if (!placed[f]) continue;
        const float d = (boxes[e].frame.translation() - boxes[f].frame.translation()).squaredNorm();
        if (d < nearest) nearest = d, next = e;
      }
    }
    const MatchTarget target(Union(members, poses, Nearest(boxes, next, placed)), frame, options);
    poses[next] = target.Align(members[next], boxes[next]);
    placed[next] = true;
  }
  std::vector<bool> all(n, true);
  for (int pass = 1; pass < options.passes; ++pass) {
    for (size_t e = 1; e < n; ++e) {
      all[e] = false;
      const MatchTarget target(Union(members, poses, Nearest(boxes, e, all)), frame, options);
      all[e] = true;
      poses[e] = target.Refine(members[e], poses[e].entity_to_reference);
    }
  }
  return poses;
}

}  // namespace percept::completion
