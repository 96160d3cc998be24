#include "core/completion/completion.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <numeric>
#include <variant>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "core/base/parallel.h"
#include "core/completion/entities.h"
#include "core/completion/free_space.h"

#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

namespace percept::completion {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

cloud::Points Gather(const cloud::Points& points, const std::vector<uint32_t>& indices) {
  cloud::Points out;
  out.reserve(indices.size());
  for (uint32_t i : indices) out.push_back(points[i]);
  return out;
}

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

// Single-linkage clusters of the entities `members` by feature distance.
std::vector<std::vector<int>> FeatureClusters(const std::vector<std::array<double, 3>>& features,
                                              const std::vector<int>& members, double threshold) {
  std::vector<int> parent(members.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t a = 0; a < members.size(); ++a) {
    for (size_t b = a + 1; b < members.size(); ++b) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        const double d = features[members[a]][k] - features[members[b]][k];
        d2 += d * d;
      }
      if (d2 < threshold * threshold)
        parent[Find(parent, static_cast<int>(a))] = Find(parent, static_cast<int>(b));
    }
  }
  std::map<int, std::vector<int>> groups;
  for (size_t a = 0; a < members.size(); ++a)
    groups[Find(parent, static_cast<int>(a))].push_back(members[a]);
  std::vector<std::vector<int>> out;
  for (auto& [root, group] : groups) out.push_back(std::move(group));
  return out;
}

cloud::Points VoxelAverage(const cloud::Points& points, double voxel) {
  std::map<std::array<int64_t, 3>, std::pair<Eigen::Vector3d, int>> cells;
  for (const auto& p : points) {
    const std::array<int64_t, 3> key = {static_cast<int64_t>(std::floor(p.x() / voxel)),
                                        static_cast<int64_t>(std::floor(p.y() / voxel)),
                                        static_cast<int64_t>(std::floor(p.z() / voxel))};
    auto& cell = cells.try_emplace(key, Eigen::Vector3d::Zero(), 0).first->second;
    cell.first += p.cast<double>();
    ++cell.second;
  }
  cloud::Points out;
  out.reserve(cells.size());
  for (const auto& [key, cell] : cells) out.push_back((cell.first / cell.second).cast<float>());
  return out;
}

// The points of `points` with points of at least `support` distinct
// sources (entities) within `radius` metres.
cloud::Points Supported(const cloud::Points& points, const std::vector<int>& source, int support,
                        double radius) {
  if (support <= 1) return points;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  cloud::Points kept;
  pcl::Indices near;
  std::vector<float> squared;
  std::vector<int> seen;
  for (size_t i = 0; i < points.size(); ++i) {
    tree.radiusSearch((*cloud)[i], radius, near, squared);
    seen.clear();
    for (int j : near) {
      if (std::find(seen.begin(), seen.end(), source[j]) == seen.end()) seen.push_back(source[j]);
      if (static_cast<int>(seen.size()) >= support) break;
    }
    if (static_cast<int>(seen.size()) >= support) kept.push_back(points[i]);
  }
  return kept.empty() ? points : kept;  // No consensus at all: keep what was seen.
}

// The indices of a cloud's finite points bucketed in cubes of `cell`
// metres, for gathering the points near a box.
class PointGrid {
 public:
  PointGrid(const cloud::Points& points, float cell) : cell_(cell) {
    for (size_t i = 0; i < points.size(); ++i) {
      if (points[i].allFinite()) cells_[Key(points[i])].push_back(static_cast<uint32_t>(i));
    }
  }
  // The points in the cells that the axis-aligned box [low, high] touches.
  std::vector<uint32_t> Near(const Eigen::Vector3f& low, const Eigen::Vector3f& high) const {
    std::vector<uint32_t> out;
    const std::array<int64_t, 3> a = Key(low), b = Key(high);
    for (int64_t x = a[0]; x <= b[0]; ++x) {
      for (int64_t y = a[1]; y <= b[1]; ++y) {
        for (int64_t z = a[2]; z <= b[2]; ++z) {
          const auto it = cells_.find({x, y, z});
          if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
        }
      }
    }
    return out;
  }

 private:
  std::array<int64_t, 3> Key(const Eigen::Vector3f& p) const {
    return {static_cast<int64_t>(std::floor(p.x() / cell_)),
            static_cast<int64_t>(std::floor(p.y() / cell_)),
            static_cast<int64_t>(std::floor(p.z() / cell_))};
  }
  float cell_;
  std::map<std::array<int64_t, 3>, std::vector<uint32_t>> cells_;
};

// Metres a context point may lie beyond its entity's box along the normal.
constexpr float kContextDepth = 0.1f;
// Metres: the cells of the grid that contexts are gathered from.
constexpr float kGridCell = 0.5f;
// Members of a sub-class whose free space a context is checked in.
constexpr size_t kContextMembers = 4;

// What Complete works on: the entities and their points.
struct Work {
  const cloud::Points& points;
  const std::vector<int32_t>& labels;
  const Options& options;
  std::vector<Entity> entities;
  std::vector<cloud::Points> entity_points;
  std::vector<std::vector<Eigen::Vector3f>> plane_normals;  // Per entity (shape.h PlaneNormals).
  std::vector<cloud::Points> match_points;  // Per entity: its points but veil points.

  std::vector<bool> mixed;  // Per input point (Options::mixed_pixel_tolerance); empty: none.

  std::vector<cloud::Points> prototype_points;  // Per entity: match points but mixed pixels.

  // The points of `indices` that go into prototypes: the match points
  // (WithoutVeil) but the mixed pixels.
  cloud::Points PrototypePoints(const std::vector<uint32_t>& indices) const {
    if (mixed.empty()) return WithoutVeil(Gather(points, indices));
    std::vector<uint32_t> kept;
    for (uint32_t i : indices) {
      if (!mixed[i]) kept.push_back(i);
    }
    return WithoutVeil(Gather(points, kept.size() >= 10 ? kept : indices));
  }

  // `entity` without its veil points (Options::viewpoint); all of it when
  // no viewpoint is known or fewer than 10 points would remain.
  cloud::Points WithoutVeil(const cloud::Points& entity) const {
    if (!options.viewpoint || options.veil_angle >= 90 || entity.size() < 10) return entity;
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    for (const auto& p : entity) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimate;
    estimate.setInputCloud(cloud);
    estimate.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    estimate.setKSearch(10);
    pcl::PointCloud<pcl::Normal> normals;
    estimate.compute(normals);
    const float limit =
        std::cos(static_cast<float>(options.veil_angle) * std::numbers::pi_v<float> / 180);
    cloud::Points kept;
    for (size_t i = 0; i < entity.size(); ++i) {
      const Eigen::Vector3f n = normals[i].getNormalVector3fMap();
      const Eigen::Vector3f ray = (*options.viewpoint - entity[i]).normalized();
      if (!n.allFinite() || std::abs(n.dot(ray)) >= limit) kept.push_back(entity[i]);
    }
    return kept.size() >= 10 ? kept : entity;
  }
  std::vector<Prototype> prototypes;
  std::unique_ptr<FreeSpace> free_space;  // With a viewpoint and free_space.margin > 0.
  std::unique_ptr<PointGrid> grid;        // Of all points, with free space and visibility.
  std::vector<cloud::Points> context;     // Per entity (Options::max_context_free).

  bool CheckVisibility() const { return grid != nullptr; }

  // Entity e's context (Options::context_ring), voxel-averaged.
  cloud::Points Context(int e) const {
    const OrientedBox& box = entities[e].box;
    const float ring = static_cast<float>(options.context_ring);
    const Eigen::Vector3f half = box.size / 2 + Eigen::Vector3f(ring, ring, kContextDepth);
    const Eigen::Vector3f reach = box.frame.linear().cwiseAbs() * half;
    const Eigen::Vector3f centre = box.frame.translation();
    const Eigen::Isometry3f to_box = box.frame.inverse();
    cloud::Points out;
    for (uint32_t i : grid->Near(centre - reach, centre + reach)) {
      if (labels[i] == entities[e].label) continue;
      const Eigen::Vector3f l = (to_box * points[i]).cwiseAbs();
      if ((l.array() > half.array()).any()) continue;
      if (l.x() <= box.size[0] / 2 && l.y() <= box.size[1] / 2) continue;  // In the opening.
      out.push_back(points[i]);
    }
    return VoxelAverage(out, options.match.voxel);
  }

  // Whether entity e, moved into the reference's frame by `to_reference`,
  // may join the members `group` (Options::max_context_free): at most that
  // share of its context lies in free space at the up to kContextMembers
  // members nearest it. True without visibility checks, context or members.
  bool Visible(int e, const Eigen::Isometry3f& to_reference, const std::vector<int>& group) const {
    if (!CheckVisibility() || context[e].empty() || group.empty()) return true;
    std::vector<std::pair<float, int>> near;
    const Eigen::Vector3f at = entities[e].box.frame.translation();
    for (int f : group) {
      if (f != e) near.emplace_back((entities[f].box.frame.translation() - at).squaredNorm(), f);
    }
    std::sort(near.begin(), near.end());
    near.resize(std::min(near.size(), kContextMembers));
    if (near.empty()) return true;
    std::vector<Eigen::Isometry3f> placements;
    for (const auto& [d, f] : near) placements.push_back(entities[f].prototype_to_entity);
    cloud::Points moved;
    for (const auto& p : context[e]) moved.push_back(to_reference * p);
    const std::vector<bool> free =
        PrototypeInFreeSpace(*free_space, moved, std::vector<int>(moved.size(), -1), placements);
    const auto through = std::count(free.begin(), free.end(), true);
    return static_cast<double>(through) <=
           options.max_context_free * static_cast<double>(moved.size());
  }

  void AddEntity(int32_t label, std::vector<uint32_t> indices) {
    Entity e;
    e.id = static_cast<int>(entities.size());
    e.label = label;
    e.indices = std::move(indices);
    entity_points.push_back(Gather(points, e.indices));
    match_points.push_back(WithoutVeil(entity_points.back()));
    prototype_points.push_back(PrototypePoints(e.indices));
    plane_normals.push_back(PlaneNormals(entity_points.back(), options.plane_distance));
    e.box = plane_normals.back().empty()
                ? FitBox(entity_points.back())
                : FitBoxOnPlane(entity_points.back(), plane_normals.back()[0]);
    entities.push_back(std::move(e));
  }

  // Each entity's box plane: of its planes, the orientation that the most
  // other entities of its class also have a plane in (within 10 degrees;
  // ties go to the larger plane). The entities of one kind share their
  // face's orientation, while a reveal, a patch of mixed pixels or the
  // part of the back seen through the opening outweighs it in some views.
  void ChooseBoxPlanes() {
    const float parallel = std::cos(10.0f * std::numbers::pi_v<float> / 180);
    for (size_t e = 0; e < entities.size(); ++e) {
      const auto& mine = plane_normals[e];
      if (mine.size() < 2) continue;
      size_t best = 0;
      int best_votes = -1;
      for (size_t c = 0; c < mine.size(); ++c) {
        int votes = 0;
        for (size_t f = 0; f < entities.size(); ++f) {
          if (f == e || entities[f].label != entities[e].label) continue;
          votes += std::any_of(
              plane_normals[f].begin(), plane_normals[f].end(),
              [&](const Eigen::Vector3f& n) { return std::abs(n.dot(mine[c])) > parallel; });
        }
        if (votes > best_votes) best_votes = votes, best = c;
      }
      entities[e].box = FitBoxOnPlane(entity_points[e], mine[best]);
    }
  }

  // The references of one class: the medoid (in feature space) of every
  // feature cluster with two members or more; occluded members are
  // outliers of their cluster, so the medoid is a complete one.
  std::vector<int> References(const std::vector<std::vector<int>>& clusters,
                              const std::vector<std::array<double, 3>>& features) const {
    std::vector<int> refs;
    for (const auto& cluster : clusters) {
      if (cluster.size() < 2) continue;
      const auto spread = [&](int a) {
        double sum = 0;
        for (int b : cluster) {
          for (int k = 0; k < 3; ++k) sum += std::abs(features[a][k] - features[b][k]);
        }
        return sum;
      };
      refs.push_back(*std::min_element(cluster.begin(), cluster.end(),
                                       [&](int a, int b) { return spread(a) < spread(b); }));
    }
    return refs;
  }

  // The sub-classes of one class: every feature cluster with two members
  // or more is one, its members matched onto its reference for their
  // poses; an entity alone in its feature cluster (an occluded one, or a
  // piece cut off by an occluder) is matched against every reference and
  // joins the one it fits best when at least min_inlier_share of its
  // points lie on it, else it is a sub-class of its own. So is a member
  // that fits its own cluster's reference with an inlier share under
  // refit_share: occluded pieces of similar size cluster in feature space
  // although each shows another part of its window, or of windows of
  // different kinds. Returns the members per sub-class, reference first.
  std::vector<std::vector<int>> Assign(const std::vector<int>& refs,
                                       const std::vector<std::vector<int>>& clusters) {
    std::vector<const std::vector<int>*> multi;
    std::vector<int> lone;
    for (const auto& cluster : clusters) {
      if (cluster.size() < 2) {
        lone.push_back(cluster.front());
      } else {
        multi.push_back(&cluster);
      }
    }
    if (CheckVisibility() && !multi.empty()) {
      std::vector<int> all;
      for (const auto& cluster : clusters) all.insert(all.end(), cluster.begin(), cluster.end());
      ForEachIndex(all.size(), [&](size_t i) { context[all[i]] = Context(all[i]); });
    }
    std::vector<std::vector<int>> groups(multi.size());
    std::vector<std::unique_ptr<MatchTarget>> targets(multi.size());
    ForEachIndex(multi.size(), [&](size_t s) {
      RegisterSubclass(*multi[s], refs[s], groups[s]);
      targets[s] = Target(groups[s]);
    });
    if (options.refit_share > 0) {
      std::vector<size_t> changed;
      for (size_t s = 0; s < groups.size(); ++s) {
        const auto poor = [&](int e) {
          return e != groups[s].front() && entities[e].inlier_share < options.refit_share;
        };
        const auto cut = std::stable_partition(groups[s].begin(), groups[s].end(),
                                               [&](int e) { return !poor(e); });
        if (cut == groups[s].end()) continue;
        lone.insert(lone.end(), cut, groups[s].end());
        groups[s].erase(cut, groups[s].end());
        changed.push_back(s);
      }
      ForEachIndex(changed.size(),
                   [&](size_t i) { targets[changed[i]] = Target(groups[changed[i]]); });
    }
    // Entities alone in feature space, each matched against every target.
    std::vector<std::pair<int, Match>> joins(lone.size(), {-1, Match{}});
    ForEachIndex(lone.size(), [&](size_t i) {
      const int e = lone[i];
      for (size_t r = 0; r < targets.size(); ++r) {
        // A reference the entity cannot fit well enough cannot take it.
        if (targets[r]->MaxInlierShare(match_points[e]) < options.min_inlier_share) continue;
        const std::optional<Match> m = VisibleMatch(*targets[r], e, groups[r]);
        if (m && (joins[i].first < 0 || m->inlier_share > joins[i].second.inlier_share))
          joins[i] = {static_cast<int>(r), *m};
      }
    });
    std::vector<std::vector<int>> singles;
    for (size_t i = 0; i < lone.size(); ++i) {
      const int e = lone[i];
      const auto& [best, match] = joins[i];
      if (best >= 0 && match.inlier_share >= options.min_inlier_share) {
        Place(e, match);
        groups[best].push_back(e);
      } else {
        entities[e].prototype_to_entity = Eigen::Isometry3f::Identity();
        entities[e].match_error = 0;
        entities[e].inlier_share = 1;
        singles.push_back({e});
      }
    }
    groups.insert(groups.end(), singles.begin(), singles.end());
    return groups;
  }

  // The pose of entity e on `target` (of the registered members `group`):
  // without visibility checks Align's (the caller compares its inlier
  // share with min_inlier_share); with them the best of Align's
  // candidates with an inlier share of at least min_inlier_share whose
  // context is Visible there, or none.
  std::optional<Match> VisibleMatch(const MatchTarget& target, int e,
                                    const std::vector<int>& group) const {
    if (!CheckVisibility()) return target.Align(match_points[e], entities[e].box);
    const std::vector<Match> candidates = target.Candidates(match_points[e], entities[e].box);
    for (const Match& m : candidates) {
      if (m.inlier_share >= options.min_inlier_share && Visible(e, m.entity_to_reference, group))
        return m;
    }
    return std::nullopt;
  }

  void Place(int e, const Match& m) {
    entities[e].prototype_to_entity = m.entity_to_reference.inverse();
    entities[e].match_error = m.rms;
    entities[e].inlier_share = m.inlier_share;
  }

  // The poses of the members of `cluster` on its reference `ref`
  // (RegisterMembers; set on the entities) and `order`, the members,
  // reference first.
  void RegisterSubclass(const std::vector<int>& cluster, int ref, std::vector<int>& order) {
    order = {ref};
    for (int e : cluster) {
      if (e != ref) order.push_back(e);
    }
    std::vector<cloud::Points> members;
    std::vector<OrientedBox> boxes;
    for (int e : order) members.push_back(match_points[e]), boxes.push_back(entities[e].box);
    const std::vector<Match> poses = RegisterMembers(members, boxes, options.match);
    for (size_t k = 1; k < order.size(); ++k) Place(order[k], poses[k]);
  }

  // The target for entities alone in feature space: the registered
  // members of `group` (reference first), which show more of the kind
  // than any one of them.
  std::unique_ptr<MatchTarget> Target(const std::vector<int>& group) const {
    cloud::Points model;
    for (int e : group) {
      const Eigen::Isometry3f to_reference = entities[e].prototype_to_entity.inverse();
      for (const auto& p : match_points[e]) model.push_back(to_reference * p);
    }
    return std::make_unique<MatchTarget>(model, entities[group.front()].box, options.match);
  }

  void BuildPrototype(int32_t label, int subclass, const std::vector<int>& group) {
    Prototype proto;
    proto.label = label;
    proto.subclass = subclass;
    proto.reference = group.front();
    cloud::Points merged;
    std::vector<int> source;  // Entity of each merged point.
    for (int e : group) {
      entities[e].subclass = subclass;
      proto.entities.push_back(e);
      const Eigen::Isometry3f to_reference = entities[e].prototype_to_entity.inverse();
      for (const auto& p : prototype_points[e])
        merged.push_back(to_reference * p), source.push_back(e);
    }
    WithoutFreeSpace(group, merged, source);
    // One entity fewer than the sub-class may miss a part (occluded there).
    const int support = std::min<int>(options.prototype_support,
                                      std::max<int>(1, static_cast<int>(group.size()) - 1));
    proto.points = VoxelAverage(Supported(merged, source, support, options.support_radius),
                                options.prototype_voxel);
    prototypes.push_back(std::move(proto));
  }

  // Leaves out the merged points of `group` (reference frame; `source`:
  // entity per point) that lie in the scan's free space at most members
  // (free_space.h); all of them when that would leave none.
  void WithoutFreeSpace(const std::vector<int>& group, cloud::Points& merged,
                        std::vector<int>& source) const {
    if (!free_space || group.size() < 2) return;
    std::vector<Eigen::Isometry3f> placements;
    std::vector<int> member(source.size());
    for (int e : group) placements.push_back(entities[e].prototype_to_entity);
    for (size_t i = 0; i < source.size(); ++i)
      member[i] =
          static_cast<int>(std::find(group.begin(), group.end(), source[i]) - group.begin());
    const std::vector<bool> free = PrototypeInFreeSpace(*free_space, merged, member, placements);
    cloud::Points kept;
    std::vector<int> kept_source;
    for (size_t i = 0; i < merged.size(); ++i) {
      if (!free[i]) kept.push_back(merged[i]), kept_source.push_back(source[i]);
    }
    if (kept.empty()) return;
    merged = std::move(kept);
    source = std::move(kept_source);
  }
};

// Pieces of one object split by an occluder: members of a group whose
// reference-box centres land within a quarter of the reference's shorter
// long edge of each other. Returns groups with such pieces merged.
std::vector<int> MergePieces(Work& w, const std::vector<int>& group) {
  if (group.size() < 2) return group;
  const OrientedBox& ref = w.entities[group.front()].box;
  const float near = 0.25f * ref.size[1];
  std::vector<int> kept;
  for (int e : group) {
    const Eigen::Vector3f at = w.entities[e].prototype_to_entity * ref.frame.translation();
    auto same = std::find_if(kept.begin(), kept.end(), [&](int k) {
      return (w.entities[k].prototype_to_entity * ref.frame.translation() - at).norm() < near;
    });
    if (same == kept.end()) {
      kept.push_back(e);
      continue;
    }
    Entity& into = w.entities[*same];
    Entity& piece = w.entities[e];
    into.indices.insert(into.indices.end(), piece.indices.begin(), piece.indices.end());
    std::sort(into.indices.begin(), into.indices.end());
    w.entity_points[*same] = Gather(w.points, into.indices);
    w.match_points[*same] = w.WithoutVeil(w.entity_points[*same]);
    w.prototype_points[*same] = w.PrototypePoints(into.indices);
    into.box = FitBoxOnPlane(w.entity_points[*same], into.box.frame.linear().col(2));
    piece.indices.clear();
  }
  return kept;
}

}  // namespace

absl::Status Options::Validate() const {
  if (!(tolerance >= 0)) return absl::InvalidArgumentError("tolerance must be >= 0 metres");
  if (min_points < 1) return absl::InvalidArgumentError("min_points must be >= 1");
  if (!(plane_distance > 0)) return absl::InvalidArgumentError("plane_distance must be > 0 metres");
  if (!(subclass_threshold >= 0))
    return absl::InvalidArgumentError("subclass_threshold must be >= 0");
  if (!(match.voxel > 0)) return absl::InvalidArgumentError("match_voxel must be > 0 metres");
  if (!(match.max_distance > 0))
    return absl::InvalidArgumentError("icp_distance must be > 0 metres");
  if (match.iterations < 1) return absl::InvalidArgumentError("icp_iterations must be >= 1");
  if (!(match.inlier_distance >= 0))
    return absl::InvalidArgumentError("inlier_distance must be >= 0 metres");
  if (match.refined_starts < 1) return absl::InvalidArgumentError("refined_starts must be >= 1");
  if (!(min_inlier_share > 0 && min_inlier_share <= 1)) {
    return absl::InvalidArgumentError("min_inlier_share must be in (0, 1]");
  }
  if (!(match.fine_distance > 0))
    return absl::InvalidArgumentError("fine_distance must be > 0 metres");
  if (match.passes < 1) return absl::InvalidArgumentError("passes must be >= 1");
  if (!(context_ring > 0)) return absl::InvalidArgumentError("context_ring must be > 0 metres");
  if (!(max_context_free >= 0 && max_context_free <= 1))
    return absl::InvalidArgumentError("max_context_free must be in [0, 1]");
  if (!(veil_angle > 0 && veil_angle <= 90))
    return absl::InvalidArgumentError("veil_angle must be in (0, 90] degrees");
  if (!(mixed_pixel_tolerance >= 0))
    return absl::InvalidArgumentError("mixed_pixel_tolerance must be >= 0 metres");
  if (!(mixed_pixel_beams > 0)) return absl::InvalidArgumentError("mixed_pixel_beams must be > 0");
  if (!(refit_share >= 0 && refit_share <= 1))
    return absl::InvalidArgumentError("refit_share must be in [0, 1]");
  if (!(match.rotation_prior >= 0))
    return absl::InvalidArgumentError("rotation_prior must be >= 0");
  if (match.fine_rotation != 0 && match.fine_rotation != 1)
    return absl::InvalidArgumentError("fine_rotation must be 0 or 1");
  if (prototype_support < 1) return absl::InvalidArgumentError("prototype_support must be >= 1");
  if (!(support_radius > 0)) return absl::InvalidArgumentError("support_radius must be > 0 metres");
  if (!(free_space.margin >= 0))
    return absl::InvalidArgumentError("free_space_margin must be >= 0 metres");
  if (!(free_space.beams > 0)) return absl::InvalidArgumentError("free_space_beams must be > 0");
  if (!(free_space.through_share >= 0 && free_space.through_share < 1))
    return absl::InvalidArgumentError("through_share must be in [0, 1)");
  if (!(prototype_voxel > 0))
    return absl::InvalidArgumentError("prototype_voxel must be > 0 metres");
  if (!(mesh.cell > 0)) return absl::InvalidArgumentError("mesh_cell must be > 0 metres");
  if (!(mesh.sigma > 0)) return absl::InvalidArgumentError("mesh_sigma must be > 0 metres");
  if (!(mesh.iso_fraction > 0 && mesh.iso_fraction < 1)) {
    return absl::InvalidArgumentError("iso_fraction must be in (0, 1)");
  }
  return absl::OkStatus();
}

absl::StatusOr<Options> Options::FromParameters(const std::map<std::string, std::string>& params) {
  Options o;
  const std::map<std::string, std::variant<double*, int*>> fields = {
      {"tolerance", &o.tolerance},
      {"min_points", &o.min_points},
      {"plane_distance", &o.plane_distance},
      {"subclass_threshold", &o.subclass_threshold},
      {"match_voxel", &o.match.voxel},
      {"icp_distance", &o.match.max_distance},
      {"icp_iterations", &o.match.iterations},
      {"inlier_distance", &o.match.inlier_distance},
      {"refined_starts", &o.match.refined_starts},
      {"fine_distance", &o.match.fine_distance},
      {"passes", &o.match.passes},
      {"fine_rotation", &o.match.fine_rotation},
      {"rotation_prior", &o.match.rotation_prior},
      {"context_ring", &o.context_ring},
      {"max_context_free", &o.max_context_free},
      {"veil_angle", &o.veil_angle},
      {"mixed_pixel_tolerance", &o.mixed_pixel_tolerance},
      {"mixed_pixel_beams", &o.mixed_pixel_beams},
      {"min_inlier_share", &o.min_inlier_share},
      {"refit_share", &o.refit_share},
      {"free_space_margin", &o.free_space.margin},
      {"free_space_beams", &o.free_space.beams},
      {"through_share", &o.free_space.through_share},
      {"prototype_voxel", &o.prototype_voxel},
      {"prototype_support", &o.prototype_support},
      {"support_radius", &o.support_radius},
      {"mesh_cell", &o.mesh.cell},
      {"mesh_sigma", &o.mesh.sigma},
      {"iso_fraction", &o.mesh.iso_fraction}};
  for (const auto& [key, raw] : params) {
    const auto field = fields.find(key);
    if (field == fields.end())
      return absl::InvalidArgumentError(absl::StrCat("unknown option '", key, "'"));
    const absl::string_view value = absl::StripAsciiWhitespace(raw);
    const bool ok = std::visit(
        [&](auto* target) {
          if constexpr (std::is_same_v<decltype(target), double*>) {
            return absl::SimpleAtod(value, target) && std::isfinite(*target);
          } else {
            return absl::SimpleAtoi(value, target);
          }
        },
        field->second);
    if (!ok) return absl::InvalidArgumentError(absl::StrCat(key, ": '", raw, "' is not a number"));
  }
  if (auto status = o.Validate(); !status.ok()) return status;
  return o;
}

absl::StatusOr<Result> Complete(const cloud::Points& points, const std::vector<int32_t>& labels,
                                const std::vector<int32_t>& classes, const Options& options,
                                const CancelToken& cancel) {
  if (auto status = options.Validate(); !status.ok()) return status;
  if (classes.empty()) return absl::InvalidArgumentError("classes: no class to complete");
  Result result;
  auto start = Clock::now();
  auto regions =
      FindEntities(points, labels, classes, options.tolerance, options.min_points, cancel);
  if (!regions.ok()) return regions.status();
  Work w{points, labels, options, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}};
  if (options.viewpoint && options.mixed_pixel_tolerance > 0) {
    std::vector<bool> tested(points.size(), false);
    for (const auto& region : *regions) {
      for (uint32_t i : region.indices) tested[i] = true;
    }
    w.mixed = MixedPixels(points, *options.viewpoint, tested,
                          {options.mixed_pixel_tolerance, options.mixed_pixel_beams});
  }
  if (options.viewpoint && options.free_space.margin > 0) {
    w.free_space =
        std::make_unique<FreeSpace>(points, *options.viewpoint, options.free_space, w.mixed);
  }
  for (auto& region : *regions) w.AddEntity(region.label, std::move(region.indices));
  w.ChooseBoxPlanes();
  if (w.free_space && options.max_context_free < 1) {
    w.grid = std::make_unique<PointGrid>(points, kGridCell);
    w.context.resize(w.entities.size());
  }
  result.seconds["entities"] = Since(start);

  start = Clock::now();
  std::vector<std::array<double, 3>> features;
  for (size_t e = 0; e < w.entities.size(); ++e) {
    features.push_back(EntityFeatures(w.entity_points[e], w.entities[e].box));
  }
  std::vector<std::vector<std::vector<int>>> clusters(classes.size());
  for (size_t c = 0; c < classes.size(); ++c) {
    std::vector<int> members;
    for (const auto& e : w.entities) {
      if (e.label == classes[c]) members.push_back(e.id);
    }
    clusters[c] = FeatureClusters(features, members, options.subclass_threshold);
  }
  const auto assign = [&](size_t c) {
    return w.Assign(w.References(clusters[c], features), clusters[c]);
  };
  // The classes are matched on all cores (each reads and sets its own
  // entities only), but a class named again, after the first's pieces
  // were merged.
  const auto repeated = [&](size_t c) {
    return std::find(classes.begin(), classes.begin() + c, classes[c]) != classes.begin() + c;
  };
  std::vector<std::vector<std::vector<int>>> groups(classes.size());
  auto match_start = Clock::now();
  ForEachIndex(classes.size(), [&](size_t c) {
    if (!repeated(c)) groups[c] = assign(c);
  });
  double matching = Since(match_start);
  for (size_t c = 0; c < classes.size(); ++c) {
    if (repeated(c)) {
      match_start = Clock::now();
      groups[c] = assign(c);
      matching += Since(match_start);
    }
    int subclass = 0;
    for (const auto& group : groups[c]) {
      if (cancel.Cancelled()) return absl::CancelledError("cancelled while matching entities");
      w.BuildPrototype(classes[c], subclass++, MergePieces(w, group));
    }
  }
  result.seconds["matching"] = matching;
  result.seconds["subclasses"] = Since(start) - matching;

  start = Clock::now();
  for (auto& proto : w.prototypes) {
    if (cancel.Cancelled()) return absl::CancelledError("cancelled while meshing");
    auto mesh = MeshPoints(proto.points, options.mesh);
    if (!mesh.ok()) return mesh.status();
    proto.mesh = *std::move(mesh);
  }
  result.seconds["meshes"] = Since(start);

  std::vector<bool> completed(points.size(), false);
  std::vector<Entity> kept;
  std::vector<int> renumber(w.entities.size(), -1);
  for (auto& e : w.entities) {
    if (e.indices.empty()) continue;  // Merged into another piece.
    for (uint32_t i : e.indices) completed[i] = true;
    renumber[e.id] = static_cast<int>(kept.size());
    e.id = renumber[e.id];
    kept.push_back(std::move(e));
  }
  for (auto& proto : w.prototypes) {
    proto.reference = renumber[proto.reference];
    std::vector<int> ids;
    for (int e : proto.entities) {
      if (renumber[e] >= 0) ids.push_back(renumber[e]);
    }
    proto.entities = std::move(ids);
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (completed[i] || !points[i].allFinite()) continue;
    result.points.push_back(points[i]);
    result.labels.push_back(labels[i]);
    result.entity.push_back(-1);
  }
  for (const auto& proto : w.prototypes) {
    for (int e : proto.entities) {
      const Entity& entity = kept[e];
      for (const auto& p : proto.points) {
        result.points.push_back(entity.prototype_to_entity * p);
        result.labels.push_back(entity.label);
        result.entity.push_back(entity.id);
      }
    }
  }
  result.meshes.resize(kept.size());
  std::vector<std::pair<const Prototype*, int>> placed;
  for (const auto& proto : w.prototypes) {
    for (int e : proto.entities) placed.emplace_back(&proto, e);
  }
  ForEachIndex(placed.size(), [&](size_t i) {
    const auto [proto, e] = placed[i];
    result.meshes[e] = proto->mesh.Transformed(kept[e].prototype_to_entity);
  });
  result.entities = std::move(kept);
  result.prototypes = std::move(w.prototypes);
  return result;
}

}  // namespace percept::completion
