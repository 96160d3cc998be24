#include "core/kitchen/regions.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <unordered_map>

#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"

namespace percept::kitchen {
namespace {

// A plane's inliers rasterized on the plane: the leaves of the region
// growing (the octree leaves of the paper, one level on the plane).
struct Grid {
  double cell = 0.01;
  std::unordered_map<uint64_t, int> id;        // (i, j) -> leaf
  std::vector<std::vector<uint32_t>> members;  // Per leaf: positions in the plane's inliers.
  std::vector<std::pair<int32_t, int32_t>> ij;
  std::vector<uint8_t> blocked;  // Per leaf: a stopper is near.

  static uint64_t Key(int32_t i, int32_t j) {
    return static_cast<uint64_t>(static_cast<uint32_t>(i)) << 32 | static_cast<uint32_t>(j);
  }
  int Find(int32_t i, int32_t j) const {
    const auto it = id.find(Key(i, j));
    return it == id.end() ? -1 : it->second;
  }
  int Add(int32_t i, int32_t j) {
    const auto [it, added] = id.emplace(Key(i, j), static_cast<int>(members.size()));
    if (added) {
      members.emplace_back();
      ij.emplace_back(i, j);
      blocked.push_back(0);
    }
    return it->second;
  }
};

std::pair<int32_t, int32_t> CellOf(const Eigen::Vector2f& q, double cell) {
  return {static_cast<int32_t>(std::floor(q.x() / cell)),
          static_cast<int32_t>(std::floor(q.y() / cell))};
}

// The leaf size: the smallest of 1, 1.5, 2, 3, 4, 6, 8, 12, 16 x min_leaf whose occupied
// leaves hold at least min_leaf_points points at the median.
double LeafSize(const std::vector<Eigen::Vector2f>& q, const RegionOptions& o) {
  double cell = o.min_leaf;
  for (double f : {1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0}) {
    cell = o.min_leaf * f;
    std::unordered_map<uint64_t, int> count;
    for (const auto& p : q) {
      const auto [i, j] = CellOf(p, cell);
      ++count[Grid::Key(i, j)];
    }
    std::vector<int> c;
    c.reserve(count.size());
    for (const auto& [k, n] : count) c.push_back(n);
    std::nth_element(c.begin(), c.begin() + c.size() / 2, c.end());
    if (!c.empty() && c[c.size() / 2] >= o.min_leaf_points) break;
  }
  return cell;
}

// Marks the leaves within stopper_radius of a stopper: a point seen
// through the plane just behind it (between stopper_min and stopper_depth
// metres on the side away from the normal), e.g. the carcass in the gap
// between two fronts.
std::vector<Eigen::Vector2f> MarkStoppers(const cloud::Points& points,
                                          const PlaneDecomposition& planes, int plane_index,
                                          const Eigen::Vector3f& u, const Eigen::Vector3f& v,
                                          const RegionOptions& o, Grid* grid) {
  std::vector<Eigen::Vector2f> stoppers;
  if (!(o.stopper_depth > o.stopper_min)) return stoppers;
  const Plane& plane = planes.planes[plane_index];
  const int reach = static_cast<int>(std::ceil(o.stopper_radius / grid->cell));
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    if (planes.plane_of_point[i] == plane_index || !p.allFinite()) continue;
    const float dist = plane.Distance(p);
    if (dist > -o.stopper_min || dist < -o.stopper_depth) continue;
    const Eigen::Vector2f q(u.dot(p), v.dot(p));
    stoppers.push_back(q);
    const auto [ci, cj] = CellOf(q, grid->cell);
    for (int di = -reach; di <= reach; ++di) {
      for (int dj = -reach; dj <= reach; ++dj) {
        if (di * di + dj * dj > reach * reach) continue;
        const int leaf = grid->Find(ci + di, cj + dj);
        if (leaf >= 0) grid->blocked[leaf] = 1;
      }
    }
  }
  return stoppers;
}

// The best cut of a region along one of its axes (axis 0: a line of
// constant u, 1: of constant v): the stoppers (gap points behind the plane)
// in 1 cm bins across the axis, 3 bins at a time, and the share of the
// region's extent along the line (2 cm cells) those stoppers cover. Cuts
// within min_split_piece of an end are not tried. Returns the coverage and
// the cut coordinate (the stoppers' mean).
std::pair<double, float> BestCut(const Eigen::Vector2f& lo, const Eigen::Vector2f& hi,
                                 const std::vector<Eigen::Vector2f>& stoppers, int axis,
                                 const RegionOptions& o) {
  const int along = 1 - axis;
  constexpr float kBin = 0.01f, kCell = 0.02f;
  const float from = lo[axis] + static_cast<float>(o.min_split_piece);
  const float to = hi[axis] - static_cast<float>(o.min_split_piece);
  if (!(to > from)) return {0, 0};
  const int bins = static_cast<int>((to - from) / kBin) + 1;
  const int cells = std::max(1, static_cast<int>((hi[along] - lo[along]) / kCell) + 1);
  std::vector<std::vector<uint8_t>> covered(bins, std::vector<uint8_t>(cells, 0));
  std::vector<double> sum(bins, 0);
  std::vector<int> count(bins, 0);
  for (const auto& s : stoppers) {
    if (s[axis] < from || s[axis] > to || s[along] < lo[along] || s[along] > hi[along]) continue;
    const int b = std::min(bins - 1, static_cast<int>((s[axis] - from) / kBin));
    const int c = std::min(cells - 1, static_cast<int>((s[along] - lo[along]) / kCell));
    covered[b][c] = 1;
    sum[b] += s[axis];
    ++count[b];
  }
  double best = 0;
  float at = 0;
  for (int b = 1; b + 1 < bins; ++b) {
    int cover = 0, n = 0;
    double total = 0;
    for (int c = 0; c < cells; ++c)
      cover += covered[b - 1][c] || covered[b][c] || covered[b + 1][c];
    for (int k = b - 1; k <= b + 1; ++k) {
      n += count[k];
      total += sum[k];
    }
    const double share = static_cast<double>(cover) / cells;
    if (n > 0 && share > best) {
      best = share;
      at = static_cast<float>(total / n);
    }
  }
  return {best, at};
}

// Splits a grown region at the gaps the stoppers did not close: a line
// across it along which the points seen through the plane (the carcass
// behind the 4 mm gap between coplanar fronts) cover at least
// split_coverage of the region's extent. The stoppers cut regions only
// where the gap was seen densely; a gap seen in patches leaks. Recursive;
// pieces keep their points (boundary points stay boundary).
void SplitAtGaps(const cloud::Points& points, const Eigen::Vector3f& u, const Eigen::Vector3f& v,
                 const std::vector<Eigen::Vector2f>& stoppers, const RegionOptions& o, Region r,
                 int depth, std::vector<Region>* out) {
  if (o.split_coverage <= 0 || o.split_coverage > 1 || depth > 8 || stoppers.empty()) {
    out->push_back(std::move(r));
    return;
  }
  std::vector<Eigen::Vector2f> q;
  q.reserve(r.points.size());
  Eigen::Vector2f lo(1e9f, 1e9f), hi(-1e9f, -1e9f);
  for (uint32_t i : r.points) {
    q.emplace_back(u.dot(points[i]), v.dot(points[i]));
    lo = lo.cwiseMin(q.back());
    hi = hi.cwiseMax(q.back());
  }
  double best = 0;
  int axis = -1;
  float at = 0;
  for (int a = 0; a < 2; ++a) {
    const auto [share, cut] = BestCut(lo, hi, stoppers, a, o);
    if (share > best) {
      best = share;
      axis = a;
      at = cut;
    }
  }
  if (axis < 0 || best < o.split_coverage) {
    out->push_back(std::move(r));
    return;
  }
  Region low = r, high = r;
  low.points.clear();
  low.boundary.clear();
  high.points.clear();
  high.boundary.clear();
  for (size_t k = 0; k < r.points.size(); ++k)
    (q[k][axis] < at ? low : high).points.push_back(r.points[k]);
  for (uint32_t i : r.boundary) {
    const float c = axis == 0 ? u.dot(points[i]) : v.dot(points[i]);
    (c < at ? low : high).boundary.push_back(i);
  }
  if (static_cast<int>(low.points.size()) < o.min_region_points ||
      static_cast<int>(high.points.size()) < o.min_region_points) {
    out->push_back(std::move(r));
    return;
  }
  SplitAtGaps(points, u, v, stoppers, o, std::move(low), depth + 1, out);
  SplitAtGaps(points, u, v, stoppers, o, std::move(high), depth + 1, out);
}

void GrowPlane(const cloud::Points& points, const PlaneDecomposition& planes, int plane_index,
               const RegionOptions& o, std::vector<Region>* out, RegionStats* stats) {
  const Plane& plane = planes.planes[plane_index];
  const size_t n = plane.inliers.size();
  Eigen::Vector3f u, v;
  PlaneAxes(plane.normal, &u, &v);
  std::vector<Eigen::Vector2f> q(n);
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f& p = points[plane.inliers[k]];
    q[k] = {u.dot(p), v.dot(p)};
  }
  Grid grid;
  grid.cell = LeafSize(q, o);
  for (size_t k = 0; k < n; ++k) {
    const auto [i, j] = CellOf(q[k], grid.cell);
    grid.members[grid.Add(i, j)].push_back(static_cast<uint32_t>(k));
  }
  const size_t occupied = grid.members.size();
  // Close one-leaf holes of a sparse scan: an empty leaf with at least 6 of
  // its 8 neighbours occupied is occupied (it holds no points).
  std::vector<std::pair<int32_t, int32_t>> fill;
  for (size_t leaf = 0; leaf < occupied; ++leaf) {
    const auto [i, j] = grid.ij[leaf];
    for (int di = -1; di <= 1; ++di) {
      for (int dj = -1; dj <= 1; ++dj) {
        if ((di || dj) && grid.Find(i + di, j + dj) < 0) fill.emplace_back(i + di, j + dj);
      }
    }
  }
  for (const auto& [i, j] : fill) {
    int around = 0;
    for (int di = -1; di <= 1; ++di) {
      for (int dj = -1; dj <= 1; ++dj)
        around += (di || dj) && grid.Find(i + di, j + dj) >= 0 &&
                  grid.Find(i + di, j + dj) < static_cast<int>(occupied);
    }
    if (around >= 6) grid.Add(i, j);
  }
  const std::vector<Eigen::Vector2f> stoppers =
      MarkStoppers(points, planes, plane_index, u, v, o, &grid);
  // Boundary leaves: blocked, or with a free 8-neighbour (a gap of at least
  // 90 degrees around the leaf, PCL's boundary criterion at leaf level).
  const size_t leaves = grid.members.size();
  std::vector<uint8_t> boundary(leaves, 0);
  for (size_t leaf = 0; leaf < leaves; ++leaf) {
    const auto [i, j] = grid.ij[leaf];
    bool edge = grid.blocked[leaf];
    for (int di = -1; di <= 1 && !edge; ++di) {
      for (int dj = -1; dj <= 1 && !edge; ++dj) edge = grid.Find(i + di, j + dj) < 0;
    }
    boundary[leaf] = edge;
  }
  // Grow from interior leaves over 4-neighbours; boundary leaves join and stop.
  std::vector<int> region_of(leaves, -1);
  int next = 0;
  for (size_t seed = 0; seed < leaves; ++seed) {
    if (boundary[seed] || region_of[seed] >= 0) continue;
    const int id = next++;
    std::vector<int> members{static_cast<int>(seed)};
    std::deque<int> queue{static_cast<int>(seed)};
    region_of[seed] = id;
    while (!queue.empty()) {
      const int leaf = queue.front();
      queue.pop_front();
      const auto [i, j] = grid.ij[leaf];
      for (int di = -1; di <= 1; ++di) {
        for (int dj = -1; dj <= 1; ++dj) {
          if (!(di || dj)) continue;
          const int m = grid.Find(i + di, j + dj);
          if (m < 0 || region_of[m] >= 0) continue;
          // Boundary leaves join from any neighbour, interior ones over edges.
          if (!boundary[m] && di && dj) continue;
          region_of[m] = id;
          members.push_back(m);
          if (!boundary[m]) queue.push_back(m);
        }
      }
    }
    size_t interior_points = 0, boundary_points = 0;
    for (int leaf : members) {
      (boundary[leaf] ? boundary_points : interior_points) += grid.members[leaf].size();
    }
    ++stats->grown;
    if (boundary_points > interior_points) {
      ++stats->removed_bad;
      continue;
    }
    if (static_cast<int>(interior_points + boundary_points) < o.min_region_points) {
      ++stats->removed_small;
      continue;
    }
    Region r;
    r.plane = plane_index;
    r.orientation = plane.orientation;
    r.normal = plane.normal;
    r.d = plane.d;
    r.leaf = grid.cell;
    for (int leaf : members) {
      for (uint32_t k : grid.members[leaf]) {
        r.points.push_back(plane.inliers[k]);
        if (boundary[leaf]) r.boundary.push_back(plane.inliers[k]);
      }
    }
    std::sort(r.points.begin(), r.points.end());
    std::sort(r.boundary.begin(), r.boundary.end());
    if (r.orientation == Orientation::kVertical) {
      SplitAtGaps(points, u, v, stoppers, o, std::move(r), 0, out);
    } else {
      out->push_back(std::move(r));
    }
  }
}

}  // namespace

absl::Status RegionOptions::Validate() const {
  if (!(min_leaf > 0)) return absl::InvalidArgumentError("min_leaf: must be > 0");
  if (min_leaf_points < 1) return absl::InvalidArgumentError("min_leaf_points: must be >= 1");
  if (!(stopper_radius >= 0)) return absl::InvalidArgumentError("stopper_radius: must be >= 0");
  if (min_region_points < 3) return absl::InvalidArgumentError("min_region_points: must be >= 3");
  if (!(split_coverage >= 0 && split_coverage <= 1))
    return absl::InvalidArgumentError("split_coverage: must be in [0, 1]");
  if (!(min_split_piece > 0)) return absl::InvalidArgumentError("min_split_piece: must be > 0");
  return absl::OkStatus();
}

void PlaneAxes(const Eigen::Vector3f& normal, Eigen::Vector3f* u, Eigen::Vector3f* v) {
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  if (std::abs(normal.z()) < 0.9f) {
    *u = up.cross(normal).normalized();  // Horizontal, along the face.
  } else {
    *u = Eigen::Vector3f::UnitY().cross(normal).normalized();
  }
  *v = normal.cross(*u).normalized();
}

absl::StatusOr<std::vector<Region>> GrowRegions(const cloud::Points& points,
                                                const PlaneDecomposition& planes,
                                                const RegionOptions& options,
                                                const CancelToken& cancel, RegionStats* stats) {
  if (auto s = options.Validate(); !s.ok()) return s;
  RegionStats local;
  if (!stats) stats = &local;
  if (planes.plane_of_point.size() != points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("the decomposition covers ",
                                                   planes.plane_of_point.size(),
                                                   " points, the cloud has ", points.size()));
  }
  std::vector<Region> out;
  for (size_t p = 0; p < planes.planes.size(); ++p) {
    if (cancel.Cancelled()) return absl::CancelledError("region growing cancelled");
    for (uint32_t i : planes.planes[p].inliers) {
      if (i >= points.size()) {
        return absl::InvalidArgumentError(
            absl::StrCat("plane ", p, " has inlier ", i, " beyond the ", points.size(), " points"));
      }
    }
    GrowPlane(points, planes, static_cast<int>(p), options, &out, stats);
  }
  return out;
}

}  // namespace percept::kitchen
