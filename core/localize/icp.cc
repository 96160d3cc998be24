#include "core/localize/icp.h"
#include "core/localize/icp_target.h"

#include <cmath>

#define PCL_NO_PRECOMPILE
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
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

struct IcpTarget::Tree {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::KdTreeFLANN<pcl::PointXYZ> index{false};
  std::vector<Eigen::Vector3d> normals;  // Per cloud point, or empty.
};

IcpTarget::IcpTarget(const cloud::Points& data) : IcpTarget(data, {}) {}

IcpTarget::IcpTarget(const cloud::Points& data, const cloud::Points& normals)
    : tree_(std::make_unique<Tree>()) {
  const bool with_normals = normals.size() == data.size();
  for (size_t i = 0; i < data.size(); ++i) {
    const auto& p = data[i];
    if (!p.allFinite()) continue;
    tree_->cloud->push_back({p.x(), p.y(), p.z()});
    if (with_normals)
      tree_->normals.push_back(normals[i].allFinite() ? Eigen::Vector3d(normals[i].cast<double>())
                                                      : Eigen::Vector3d::Zero());
  }
  if (!tree_->cloud->empty()) tree_->index.setInputCloud(tree_->cloud);
}

bool IcpTarget::has_normals() const { return !tree_->normals.empty(); }

IcpTarget::~IcpTarget() = default;

size_t IcpTarget::size() const { return tree_->cloud->size(); }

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
  const pcl::PointCloud<pcl::PointXYZ>::Ptr& target = prepared.tree().cloud;
  const pcl::KdTreeFLANN<pcl::PointXYZ>& tree = prepared.tree().index;
  std::vector<Eigen::Vector3d> source;
  for (const auto& p : model)
    if (p.allFinite()) source.push_back(p.cast<double>());
  if (static_cast<int>(target->size()) < o.min_pairs ||
      static_cast<int>(source.size()) < o.min_pairs)
    return absl::InvalidArgumentError(absl::StrCat("icp needs at least ", o.min_pairs,
                                                   " finite model and data points (model ",
                                                   source.size(), ", data ", target->size(), ")"));
  IcpResult r;
  r.pose = initial;
  double limit = o.max_distance;
  const bool plane = o.point_to_plane && !o.upright && prepared.has_normals();
  std::vector<int> index(1);
  std::vector<float> sq(1);
  for (int it = 0; it < o.iterations; ++it) {
    if (cancel.Cancelled()) return absl::CancelledError("icp cancelled");
    Eigen::Matrix3Xd from(3, source.size()), to(3, source.size()), normal(3, source.size());
    int pairs = 0;
    double sum_sq = 0;
    for (const auto& m : source) {
      const Eigen::Vector3d p = r.pose * m;
      const pcl::PointXYZ q(static_cast<float>(p.x()), static_cast<float>(p.y()),
                            static_cast<float>(p.z()));
      if (tree.nearestKSearch(q, 1, index, sq) < 1 || sq[0] > limit * limit) continue;
      from.col(pairs) = p;
      to.col(pairs) = (*target)[index[0]].getVector3fMap().cast<double>();
      if (plane) normal.col(pairs) = prepared.tree().normals[index[0]];
      sum_sq += sq[0];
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
    if (o.upright) {
      // Yaw about z and a translation: 2D Umeyama in x y, mean offset in z.
      const Eigen::Matrix2Xd f2 = from.leftCols(pairs).topRows<2>(),
                             t2 = to.leftCols(pairs).topRows<2>();
      const Eigen::Matrix3d u2 = Eigen::umeyama(f2, t2, false);
      update = Eigen::Matrix4d::Identity();
      update.block<2, 2>(0, 0) = u2.block<2, 2>(0, 0);
      update.block<2, 1>(0, 3) = u2.block<2, 1>(0, 2);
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
