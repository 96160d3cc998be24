// GCC 12 reports a false -Wstringop-overread inside Eigen::umeyama on
// 2 x N matrices (a packet store into the 3 x 3 result) depending on how the
// ICP loop is inlined; the access is within the object.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wstringop-overread"
#endif
#include "core/localize/icp.h"
#include "core/localize/icp_target.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/result_set.h>
#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"

namespace percept::localize {

absl::Status IcpOptions::Validate() const {
  if (iterations < 1 || iterations > 10000)
    return absl::InvalidArgumentError("icp iterations must be in [1, 10000]");
  if (!(max_distance > 0)) return absl::InvalidArgumentError("icp max_distance must be > 0");
  if (!(min_distance > 0 && min_distance <= max_distance))
    return absl::InvalidArgumentError("icp min_distance must be in (0, max_distance]");
  if (!(shrink > 0 && shrink <= 1))
    return absl::InvalidArgumentError("icp shrink must be in (0, 1]");
  if (!(tolerance >= 0)) return absl::InvalidArgumentError("icp tolerance must be >= 0");
  if (min_pairs < 3) return absl::InvalidArgumentError("icp min_pairs must be >= 3");
  return absl::OkStatus();
}

// FLANN's single kd-tree (what pcl::KdTreeFLANN builds, same leaf size),
// used directly so that a search can start with the ICP's distance limit
// as its bound (NearestWithin).
namespace {

// The squared distance as flann::L2_Simple sums it (the same float).
float SquaredDistance(const float* a, const float* b) {
  float sum = 0;
  for (int i = 0; i < 3; ++i) {
    const float diff = a[i] - b[i];
    sum += diff * diff;
  }
  return sum;
}

// The target's points binned in cubic cells (a dense grid over their
// bounding box, points listed cell by cell): a search whose bound is
// small (an ICP pair from the previous iteration a few millimetres away)
// reads the few cells the bound's cube touches instead of descending the
// kd-tree. Nearest by the kd-tree's float distance, ties to the lower
// index.
constexpr float kGridCell = 0.01f;  // Metres.

class CellGrid {
 public:
  static constexpr size_t kMaxCells = size_t{1} << 22;
  static constexpr int kMaxRowsPerSearch = 16;

  // Empty (every search declined) when the box would need more than
  // kMaxCells cells of `cell` metres.
  CellGrid(const std::vector<float>& xyz, float cell) {
    const size_t n = xyz.size() / 3;
    if (n == 0) return;
    Eigen::Array3f low = Eigen::Array3f::Constant(std::numeric_limits<float>::max());
    Eigen::Array3f high = -low;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Array3f p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
      low = low.min(p), high = high.max(p);
    }
    double cells = 1;
    for (int a = 0; a < 3; ++a) {
      dims_[a] = static_cast<int>(std::floor((high[a] - low[a]) / cell)) + 1;
      cells *= dims_[a];
    }
    if (cells > kMaxCells) return;
    low_ = low, cell_ = cell;
    std::vector<uint32_t> of(n);
    start_.assign(static_cast<size_t>(cells) + 1, 0);
    for (size_t i = 0; i < n; ++i) ++start_[(of[i] = CellOf(&xyz[3 * i])) + 1];
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    std::vector<uint32_t> next(start_.begin(), start_.end() - 1);
    xyz_.resize(3 * n);
    index_.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const uint32_t at = next[of[i]]++;
      std::copy_n(&xyz[3 * i], 3, &xyz_[3 * at]);
      index_[at] = static_cast<int>(i);
    }
  }

  // The nearest point with a squared distance below `worst` (exclusive),
  // *worst set to its distance; -1 when none. false: declined (the bound's
  // cube spans more than kMaxRowsPerSearch rows of cells and the 3 x 3 x 3
  // cells around q prove no nearest); *worst is then a bound for the
  // caller's search (lowered to what those cells hold).
  bool Nearest(const float* q, float* worst, int* found) const {
    *found = -1;
    if (start_.empty()) return false;
    // The cube around q that holds every point within the bound, widened
    // by a rounding margin.
    Box box;
    const float r = std::sqrt(*worst) * 1.0001f + 1e-6f;
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = std::max(0, static_cast<int>(std::floor((q[a] - r - low_[a]) / cell_)));
      box.hi[a] =
          std::min(dims_[a] - 1, static_cast<int>(std::floor((q[a] + r - low_[a]) / cell_)));
      if (box.lo[a] > box.hi[a]) return true;
    }
    if (box.rows() <= kMaxRowsPerSearch) return Search(box, q, worst, found), true;
    // The cells next to q's: their nearest is the nearest overall when it is
    // nearer than any point beyond them can be.
    Box near;
    float beyond = std::numeric_limits<float>::max();
    for (int a = 0; a < 3; ++a) {
      const int c =
          std::clamp(static_cast<int>(std::floor((q[a] - low_[a]) / cell_)), 0, dims_[a] - 1);
      near.lo[a] = std::max(0, c - 1), near.hi[a] = std::min(dims_[a] - 1, c + 1);
      if (near.lo[a] > 0) beyond = std::min(beyond, q[a] - (low_[a] + near.lo[a] * cell_));
      if (near.hi[a] < dims_[a] - 1)
        beyond = std::min(beyond, low_[a] + (near.hi[a] + 1) * cell_ - q[a]);
    }
    Search(near, q, worst, found);
    beyond = std::max(0.0f, beyond) * 0.9999f;
    return *found >= 0 && *worst < beyond * beyond;
  }

 private:
  struct Box {
    std::array<int, 3> lo, hi;  // Cells, inclusive.
    long rows() const { return static_cast<long>(hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1); }
  };

  void Search(const Box& box, const float* q, float* worst, int* found) const {
    for (int z = box.lo[2]; z <= box.hi[2]; ++z)
      for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
        const size_t row = (static_cast<size_t>(z) * dims_[1] + y) * dims_[0];
        for (uint32_t k = start_[row + box.lo[0]]; k < start_[row + box.hi[0] + 1]; ++k) {
          const float d = SquaredDistance(q, &xyz_[3 * k]);
          if (d < *worst || (d == *worst && *found >= 0 && index_[k] < *found))
            *worst = d, *found = index_[k];
        }
      }
  }

  uint32_t CellOf(const float* p) const {
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<int>(std::floor((p[a] - low_[a]) / cell_)), 0, dims_[a] - 1);
    return static_cast<uint32_t>((static_cast<size_t>(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0]);
  }

  Eigen::Array3f low_ = Eigen::Array3f::Zero();
  float cell_ = 1;
  std::array<int, 3> dims_{};
  std::vector<uint32_t> start_;  // Per cell (x fastest) its first point; one past the end last.
  std::vector<float> xyz_;       // In cell order.
  std::vector<int> index_;       // Their indices in the target.
};

}  // namespace

struct IcpTarget::Tree {
  std::vector<float> xyz;  // 3 per point.
  std::vector<Eigen::Vector3d> points;
  std::unique_ptr<flann::KDTreeSingleIndex<flann::L2_Simple<float>>> index;
  std::unique_ptr<CellGrid> grid;
  std::vector<Eigen::Vector3d> normals;  // Per point, or empty.
};

namespace {

// FLANN result set for the nearest point with a squared distance of at
// most `limit_sq`: the search prunes every branch farther than the bound
// from the start, so a query far from the target costs a few nodes instead
// of a descent to its nearest point (which ICP would reject anyway).
class NearestWithin : public flann::ResultSet<float> {
 public:
  // `bound_sq`: a squared distance known to be reached (the previous
  // match's), a tighter start than the limit; the result is the same.
  NearestWithin(double limit_sq, float bound_sq)
      : limit_sq_(limit_sq),
        worst_(std::nextafter(std::min(static_cast<float>(limit_sq), bound_sq),
                              std::numeric_limits<float>::max())) {}
  bool full() const override { return true; }
  void addPoint(float dist, size_t index) override {
    if (dist < worst_) worst_ = dist, index_ = static_cast<int>(index);
  }
  float worstDist() const override { return worst_; }
  // The point's index, -1 when none lies within the limit.
  int found() const { return index_ >= 0 && worst_ <= limit_sq_ ? index_ : -1; }
  float squared_distance() const { return worst_; }

 private:
  double limit_sq_;
  float worst_;
  int index_ = -1;
};

// The target's nearest point to q with a squared distance of at most
// limit_sq, -1 when none; `bound_sq` a squared distance known to be
// reached. The grid where it takes the search, else the kd-tree.
int NearestOf(const IcpTarget::Tree& tree, const float* q, double limit_sq, float bound_sq,
              float* squared_distance) {
  float worst = std::nextafter(std::min(static_cast<float>(limit_sq), bound_sq),
                               std::numeric_limits<float>::max());
  int found = -1;
  if (tree.grid && tree.grid->Nearest(q, &worst, &found)) {
    *squared_distance = worst;
    return found >= 0 && worst <= limit_sq ? found : -1;
  }
  // A point the grid found bounds the kd-tree's search.
  if (found >= 0) bound_sq = std::min(bound_sq, worst);
  NearestWithin nearest(limit_sq, bound_sq);
  tree.index->findNeighbors(nearest, q, flann::SearchParams(-1, 0, false));
  *squared_distance = nearest.squared_distance();
  return nearest.found();
}

}  // namespace

IcpTarget::IcpTarget(const cloud::Points& data) : IcpTarget(data, {}) {}

IcpTarget::IcpTarget(const cloud::Points& data, const cloud::Points& normals)
    : tree_(std::make_unique<Tree>()) {
  const bool with_normals = normals.size() == data.size();
  for (size_t i = 0; i < data.size(); ++i) {
    const auto& p = data[i];
    if (!p.allFinite()) continue;
    tree_->xyz.insert(tree_->xyz.end(), {p.x(), p.y(), p.z()});
    tree_->points.push_back(p.cast<double>());
    if (with_normals)
      tree_->normals.push_back(normals[i].allFinite() ? Eigen::Vector3d(normals[i].cast<double>())
                                                      : Eigen::Vector3d::Zero());
  }
  if (tree_->points.empty()) return;
  tree_->index = std::make_unique<flann::KDTreeSingleIndex<flann::L2_Simple<float>>>(
      flann::Matrix<float>(tree_->xyz.data(), tree_->points.size(), 3),
      flann::KDTreeSingleIndexParams(15));
  tree_->index->buildIndex();
  tree_->grid = std::make_unique<CellGrid>(tree_->xyz, kGridCell);
}

bool IcpTarget::has_normals() const { return !tree_->normals.empty(); }

IcpTarget::~IcpTarget() = default;

size_t IcpTarget::size() const { return tree_->points.size(); }

namespace {

// One linearised point-to-plane step: the small rotation w and translation
// t minimising sum(((p + w x p + t) - q) . n)^2 over the pairs (p, q, n);
// pairs with a zero normal do not count.
Eigen::Matrix4d PointToPlaneStep(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to,
                                 const Eigen::Matrix3Xd& normals) {
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (Eigen::Index i = 0; i < from.cols(); ++i) {
    const Eigen::Vector3d n = normals.col(i);
    if (n.squaredNorm() < 0.5) continue;
    Eigen::Matrix<double, 6, 1> row;
    row << Eigen::Vector3d(from.col(i)).cross(n), n;
    a += row * row.transpose();
    b += row * (Eigen::Vector3d(to.col(i) - from.col(i)).dot(n));
  }
  Eigen::Matrix4d update = Eigen::Matrix4d::Identity();
  const Eigen::Matrix<double, 6, 1> x = a.ldlt().solve(b);
  if (!x.allFinite()) return update;
  const Eigen::Vector3d w = x.head<3>();
  if (w.norm() > 1e-12)
    update.block<3, 3>(0, 0) = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  update.block<3, 1>(0, 3) = x.tail<3>();
  return update;
}

// The upright point-to-plane step: the small yaw about the vertical axis
// through the pairs' centroid and the translation (horizontal only with
// keep_height) minimising sum(((p + w e_z x p + t) - q) . n)^2; pairs with a
// zero normal do not count, directions without a constraint do not move.
Eigen::Matrix4d UprightPointToPlaneStep(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to,
                                        const Eigen::Matrix3Xd& normals, bool keep_height) {
  const Eigen::Vector3d c = from.rowwise().mean();
  const int dof = keep_height ? 3 : 4;
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  for (Eigen::Index i = 0; i < from.cols(); ++i) {
    const Eigen::Vector3d n = normals.col(i);
    if (n.squaredNorm() < 0.5) continue;
    const Eigen::Vector3d p = from.col(i) - c;
    const Eigen::Vector4d row(n.y() * p.x() - n.x() * p.y(), n.x(), n.y(), keep_height ? 0 : n.z());
    a += row * row.transpose();
    b += row * Eigen::Vector3d(to.col(i) - from.col(i)).dot(n);
  }
  // A tiny ridge keeps the unconstrained directions (all normals vertical,
  // say) still instead of singular.
  const double ridge = 1e-9 * (a.trace() + 1e-12);
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  x.head(dof) = (a.topLeftCorner(dof, dof) + ridge * Eigen::MatrixXd::Identity(dof, dof))
                    .ldlt()
                    .solve(b.head(dof));
  Eigen::Matrix4d update = Eigen::Matrix4d::Identity();
  if (!x.allFinite()) return update;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(x[0], Eigen::Vector3d::UnitZ()).toRotationMatrix();
  update.block<3, 3>(0, 0) = r;
  update.block<3, 1>(0, 3) = c - r * c + Eigen::Vector3d(x[1], x[2], x[3]);
  return update;
}

}  // namespace

absl::StatusOr<IcpResult> Icp(const cloud::Points& model, const cloud::Points& data,
                              const Eigen::Isometry3d& initial, const IcpOptions& o,
                              const CancelToken& cancel) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  const IcpTarget prepared(data);
  return Icp(model, prepared, initial, o, cancel);
}

absl::StatusOr<IcpResult> Icp(const cloud::Points& model, const IcpTarget& prepared,
                              const Eigen::Isometry3d& initial, const IcpOptions& o,
                              const CancelToken& cancel) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  const IcpTarget::Tree& tree = prepared.tree();
  std::vector<Eigen::Vector3d> source;
  for (const auto& p : model)
    if (p.allFinite()) source.push_back(p.cast<double>());
  if (static_cast<int>(tree.points.size()) < o.min_pairs ||
      static_cast<int>(source.size()) < o.min_pairs)
    return absl::InvalidArgumentError(
        absl::StrCat("icp needs at least ", o.min_pairs, " finite model and data points (model ",
                     source.size(), ", data ", tree.points.size(), ")"));
  IcpResult r;
  r.pose = initial;
  double limit = o.max_distance;
  const bool plane = o.point_to_plane && prepared.has_normals();
  // Per model point its match in the previous iteration (-1: none): the
  // distance to it bounds the search for the new nearest point.
  std::vector<int> previous(source.size(), -1);
  Eigen::Matrix3Xd from(3, source.size()), to(3, source.size()), normal(3, source.size());
  for (int it = 0; it < o.iterations; ++it) {
    if (cancel.Cancelled()) return absl::CancelledError("icp cancelled");
    int pairs = 0;
    double sum_sq = 0;
    for (size_t k = 0; k < source.size(); ++k) {
      const Eigen::Vector3d p = r.pose * source[k];
      const float q[3] = {static_cast<float>(p.x()), static_cast<float>(p.y()),
                          static_cast<float>(p.z())};
      const float bound = previous[k] >= 0 ? SquaredDistance(q, &tree.xyz[3 * previous[k]])
                                           : std::numeric_limits<float>::max();
      float squared_distance = 0;
      const int found = NearestOf(tree, q, limit * limit, bound, &squared_distance);
      previous[k] = found;
      if (found < 0) continue;
      from.col(pairs) = p;
      to.col(pairs) = tree.points[found];
      if (plane) normal.col(pairs) = tree.normals[found];
      sum_sq += squared_distance;
      ++pairs;
    }
    r.iterations = it + 1;
    r.pairs = pairs;
    r.fitness = static_cast<double>(pairs) / source.size();
    r.rms = pairs > 0 ? std::sqrt(sum_sq / pairs) : 0;
    if (pairs < o.min_pairs)
      return absl::FailedPreconditionError(
          absl::StrCat("icp: only ", pairs, " pairs within ", limit, " m in iteration ", it));
    Eigen::Matrix4d update;
    if (o.upright && plane) {
      update = UprightPointToPlaneStep(from.leftCols(pairs), to.leftCols(pairs),
                                       normal.leftCols(pairs), o.keep_height);
    } else if (o.upright) {
      // Yaw about z and a translation: 2D Umeyama in x y, mean offset in z.
      const Eigen::Matrix2Xd f2 = from.leftCols(pairs).topRows<2>(),
                             t2 = to.leftCols(pairs).topRows<2>();
      const Eigen::Matrix3d u2 = Eigen::umeyama(f2, t2, false);
      update = Eigen::Matrix4d::Identity();
      update.block<2, 2>(0, 0) = u2.block<2, 2>(0, 0);
      update.block<2, 1>(0, 3) = u2.block<2, 1>(0, 2);
      if (!o.keep_height)
        update(2, 3) = (to.leftCols(pairs).row(2) - from.leftCols(pairs).row(2)).mean();
    } else if (plane) {
      update = PointToPlaneStep(from.leftCols(pairs), to.leftCols(pairs), normal.leftCols(pairs));
    } else {
      update = Eigen::umeyama(from.leftCols(pairs), to.leftCols(pairs), false);
    }
    Eigen::Isometry3d step(update);
    r.pose = step * r.pose;
    double moved = 0;
    for (int c = 0; c < pairs; c += std::max(1, pairs / 32))
      moved = std::max(moved, (step * Eigen::Vector3d(from.col(c)) - from.col(c)).norm());
    const bool at_floor = limit <= o.min_distance * 1.0000001;
    limit = std::max(o.min_distance, limit * o.shrink);
    if (at_floor && moved <= o.tolerance) {
      r.converged = true;
      break;
    }
  }
  return r;
}

}  // namespace percept::localize
