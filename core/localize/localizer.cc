#include "core/localize/localizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>

#define PCL_NO_PRECOMPILE
#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include "absl/strings/str_cat.h"
#include "core/base/parallel.h"
#include "core/localize/icp_target.h"

namespace percept::localize {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

cloud::Points Voxelize(const cloud::Points& points, double voxel) {
  std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3d, int>> cells;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    auto [it, added] = cells.try_emplace(
        {static_cast<int>(std::floor(p.x() / voxel)), static_cast<int>(std::floor(p.y() / voxel)),
         static_cast<int>(std::floor(p.z() / voxel))},
        Eigen::Vector3d::Zero(), 0);
    auto& c = it->second;
    c.first += p.cast<double>();
    ++c.second;
  }
  cloud::Points out;
  for (const auto& [key, c] : cells) out.push_back((c.first / c.second).cast<float>());
  return out;
}

}  // namespace

LocalizeOptions::LocalizeOptions() {
  coarse.upright = true;
  coarse.iterations = 20;
  coarse.max_distance = 0.3;
  coarse.min_distance = 0.05;
  coarse.shrink = 0.85;
  coarse.keep_height = true;
  fine.upright = true;
  fine.keep_height = true;
  fine.point_to_plane = true;
  fine.iterations = 40;
  fine.max_distance = 0.08;
  fine.min_distance = 0.02;
  fine.shrink = 0.9;
}

absl::Status LocalizeOptions::Validate() const {
  for (const absl::Status& s :
       {render.Validate(), detect.Validate(), coarse.Validate(), fine.Validate(), gas.Validate()})
    if (!s.ok()) return s;
  if (!(depth_margin > 0)) return absl::InvalidArgumentError("localize depth_margin must be > 0");
  if (!(max_slide > 0)) return absl::InvalidArgumentError("localize max_slide must be > 0");
  if (yaw_starts < 1 || yaw_starts > 72)
    return absl::InvalidArgumentError("localize yaw_starts must be in [1, 72]");
  if (refined_starts < 1 || refined_starts > yaw_starts)
    return absl::InvalidArgumentError("localize refined_starts must be in [1, yaw_starts]");
  if (!(layer_gap >= 0)) return absl::InvalidArgumentError("localize layer_gap must be >= 0");
  if (retry_layers < 0 || retry_layers > 16)
    return absl::InvalidArgumentError("localize retry_layers must be in [0, 16]");
  if (!(retry_score >= 0)) return absl::InvalidArgumentError("localize retry_score must be >= 0");
  if (!(free_space_weight >= 0))
    return absl::InvalidArgumentError("localize free_space_weight must be >= 0");
  if (free_space_window < 0 || free_space_window > 8)
    return absl::InvalidArgumentError("localize free_space_window must be in [0, 8]");
  if (!(free_space_margin > 0))
    return absl::InvalidArgumentError("localize free_space_margin must be > 0");
  if (polish_turns < 0 || polish_turns > 11)
    return absl::InvalidArgumentError("localize polish_turns must be in [0, 11]");
  if (!(polish_shift >= 0)) return absl::InvalidArgumentError("localize polish_shift must be >= 0");
  if (polish_iterations < 0 || polish_iterations > 10000)
    return absl::InvalidArgumentError("localize polish_iterations must be in [0, 10000]");
  if (polish_rounds < 0 || polish_rounds > 8)
    return absl::InvalidArgumentError("localize polish_rounds must be in [0, 8]");
  if (coarse_points < 0) return absl::InvalidArgumentError("localize coarse_points must be >= 0");
  if (coarse_survivors < 1)
    return absl::InvalidArgumentError("localize coarse_survivors must be >= 1");
  if (coarse_prune_after < 1)
    return absl::InvalidArgumentError("localize coarse_prune_after must be >= 1");
  if (threads < 1 || threads > 64)
    return absl::InvalidArgumentError("localize threads must be in [1, 64]");
  if (!(verify_min_fitness >= 0 && verify_min_fitness <= 1))
    return absl::InvalidArgumentError("localize verify_min_fitness must be in [0, 1]");
  if (!(verify_max_free_space >= 0 && verify_max_free_space <= 1))
    return absl::InvalidArgumentError("localize verify_max_free_space must be in [0, 1]");
  if (!(same_object_share >= 0 && same_object_share <= 1))
    return absl::InvalidArgumentError("localize same_object_share must be in [0, 1]");
  if (!(merge_distance >= 0))
    return absl::InvalidArgumentError("localize merge_distance must be >= 0");
  return absl::OkStatus();
}

absl::Status Prepare(ClassModel* m, const NeuralGasOptions& gas, double voxel) {
  for (const Cascade* c : {&m->depth, &m->reflectance}) {
    if (absl::Status s = c->Validate(); !s.ok()) return s;
    if (c->width != m->object.width || c->height != m->object.height)
      return absl::InvalidArgumentError(absl::StrCat(
          "class '", m->object.name, "': cascade '", c->name, "' window ", c->width, "x", c->height,
          " differs from the class's ", m->object.width, "x", m->object.height));
  }
  if (m->points.empty()) return absl::OkStatus();
  if (m->samples.empty()) {
    auto samples = NeuralGas(m->points, gas);
    if (!samples.ok()) return samples.status();
    m->samples = std::move(*samples);
  }
  m->points = Voxelize(m->points, voxel);
  m->radius = ModelRadius(m->points);
  m->normals = ModelNormals(m->points, std::max(0.03, 2.5 * voxel));
  m->target = std::make_shared<const IcpTarget>(m->points, m->normals);
  return absl::OkStatus();
}

FreeSpace FreeSpaceCheck(const cloud::Points& model, const Eigen::Isometry3d& pose,
                         const RenderedView& view, double margin, int window,
                         const cloud::Points& normals) {
  const Eigen::Vector3d origin = view.world_from_camera.translation();
  const bool weighted = normals.size() == model.size();
  FreeSpace f;
  const size_t step = std::max<size_t>(1, model.size() / 2000);
  const int cols = view.range.cols, rows = view.range.rows;
  for (size_t k = 0; k < model.size(); k += step) {
    const Eigen::Vector3d w = pose * model[k].cast<double>();
    Eigen::Vector2d px;
    if (!view.Project(w, &px, nullptr)) continue;
    const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
    if (u < 0 || v < 0 || u >= cols || v >= rows) continue;
    // The nearest surface measured around the point's pixel.
    float nearest = std::numeric_limits<float>::infinity();
    for (int y = std::max(0, v - window); y <= std::min(rows - 1, v + window); ++y)
      for (int x = std::max(0, u - window); x <= std::min(cols - 1, u + window); ++x)
        if (const float r = view.range.at<float>(y, x); r > 0) nearest = std::min(nearest, r);
    if (!std::isfinite(nearest)) continue;
    const double range = (w - origin).norm();
    // A surface seen edge-on has no area in the laser's view.
    const double weight =
        weighted ? std::abs((pose.linear() * normals[k].cast<double>()).dot((w - origin) / range))
                 : 1.0;
    if (range < nearest - margin)
      f.violating += weight;
    else if (range <= nearest + margin)
      f.supported += weight;
  }
  return f;
}

cloud::Points ModelNormals(const cloud::Points& points, double radius) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : points) cloud->push_back({p.x(), p.y(), p.z()});
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimate;
  estimate.setInputCloud(cloud);
  estimate.setSearchMethod(
      pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  estimate.setRadiusSearch(radius);
  pcl::PointCloud<pcl::Normal> normals;
  estimate.compute(normals);
  cloud::Points out;
  for (const pcl::Normal& n : normals) {
    const Eigen::Vector3f v(n.normal_x, n.normal_y, n.normal_z);
    out.push_back(v.allFinite() ? v : Eigen::Vector3f::Zero());
  }
  return out;
}

double ModelRadius(const cloud::Points& points) {
  std::vector<double> r;
  for (const auto& p : points)
    if (p.allFinite()) r.push_back(p.head<2>().norm());
  if (r.empty()) return 0;
  std::nth_element(r.begin(), r.begin() + r.size() * 9 / 10, r.end());
  return r[r.size() * 9 / 10];
}

namespace {

// Ray casting (V-A): the points drawn into the box, less the floor, split
// into depth layers (runs of occupied 5 cm range bins; an occupied bin
// holds >= 3 points and >= 1 % of the box's points; layers part where
// layer_gap or more is empty). The object is the nearest layer whose image
// extent (5th to 95th percentile of its pixels) spans >= 50 % of the box's
// height and >= 20 % of its width (an occluder in front covers part of the
// box only; the background behind the object is farther; the box is
// widened to the class's aspect, so its width says little), or the largest
// layer when none does; the data are the points from `depth` (the model's
// size) before that layer's front (an object's nearer parts, like a
// chair's front legs, may form a layer of their own) to its back, at most
// depth_margin behind its front. layer_gap 0: the previous rule, the 10th
// percentile of the box's ranges less 10 cm as the front and depth_margin
// behind that.
struct Candidate {
  int index;
  double range;
  Eigen::Vector2d pixel;
};

// The box's points (less the floor) by range, and the range intervals
// [front, back] that may hold the object: the chosen layer's first, then
// (layer_gap > 0) the box's other layers, nearest first, each from
// `depth` before its front (not before the previous layer's back) to its
// back.
struct Cast {
  std::vector<Candidate> candidates;
  std::vector<std::pair<double, double>> intervals;
};

Cast CastBox(const cloud::Points& points, const RenderedView& view, const cv::Rect& box,
             const LocalizeOptions& o, double depth) {
  Cast cast;
  std::vector<Candidate>& candidates = cast.candidates;
  const Eigen::Vector3d origin = view.world_from_camera.translation();
  for (int i : PointsInBox(points, view, box, 0)) {
    const Eigen::Vector3f& p = points[i];
    if (std::isfinite(o.floor_height) && p.z() < o.floor_height + 0.03) continue;
    Candidate c{i, (p.cast<double>() - origin).norm(), Eigen::Vector2d::Zero()};
    view.Project(p.cast<double>(), &c.pixel, nullptr);
    candidates.push_back(c);
  }
  if (candidates.empty()) return cast;
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.range < b.range; });
  const double front = candidates[candidates.size() / 10].range - 0.1;
  if (o.layer_gap <= 0) {
    cast.intervals.emplace_back(front, front + 0.1 + o.depth_margin);
    return cast;
  }
  constexpr double kBin = 0.05;
  const double first = candidates.front().range;
  const int bins = static_cast<int>((candidates.back().range - first) / kBin) + 1;
  std::vector<int> count(bins, 0);
  for (const Candidate& c : candidates) ++count[static_cast<int>((c.range - first) / kBin)];
  const int occupied = std::max<int>(3, static_cast<int>(candidates.size() / 100));
  const int gap_bins = std::max(1, static_cast<int>(std::lround(o.layer_gap / kBin)));
  // Layers as [first bin, last bin].
  std::vector<std::pair<int, int>> layers;
  for (int b = 0; b < bins; ++b) {
    if (count[b] < occupied) continue;
    if (!layers.empty() && b - layers.back().second <= gap_bins)
      layers.back().second = b;
    else
      layers.emplace_back(b, b);
  }
  const auto extent = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() * 95 / 100] - v[v.size() * 5 / 100];
  };
  int chosen = -1, largest = -1;
  size_t largest_size = 0;
  for (size_t l = 0; l < layers.size() && chosen < 0; ++l) {
    const double lo = first + layers[l].first * kBin, hi = first + (layers[l].second + 1) * kBin;
    std::vector<double> us, vs;
    for (const Candidate& c : candidates)
      if (c.range >= lo && c.range < hi) us.push_back(c.pixel.x()), vs.push_back(c.pixel.y());
    if (us.size() > largest_size) largest_size = us.size(), largest = static_cast<int>(l);
    if (us.size() >= 10 && extent(vs) >= 0.5 * box.height && extent(us) >= 0.2 * box.width)
      chosen = static_cast<int>(l);
  }
  if (chosen < 0) chosen = largest;
  if (chosen < 0) {
    cast.intervals.emplace_back(front, front + 0.1 + o.depth_margin);
    return cast;
  }
  // Parts of the object nearer than its layer (a chair's front legs before
  // its back) lie within the object's depth of it.
  const auto interval = [&](int l, double not_before) {
    const double layer_front = first + layers[l].first * kBin;
    return std::make_pair(
        std::max(not_before, layer_front - depth),
        std::min(first + (layers[l].second + 1) * kBin, layer_front + o.depth_margin));
  };
  cast.intervals.push_back(interval(chosen, -std::numeric_limits<double>::infinity()));
  for (int l = 0; l < static_cast<int>(layers.size()); ++l)
    if (l != chosen)
      cast.intervals.push_back(interval(l, l > 0 ? first + (layers[l - 1].second + 1) * kBin
                                                 : -std::numeric_limits<double>::infinity()));
  return cast;
}

void Select(const Cast& cast, const cloud::Points& points, size_t interval, cloud::Points* data,
            std::vector<int>* indices) {
  data->clear();
  indices->clear();
  const auto [front, back] = cast.intervals[interval];
  for (const Candidate& c : cast.candidates)
    if (c.range >= front && c.range <= back) {
      data->push_back(points[c.index]);
      indices->push_back(c.index);
    }
}

// The centroid of the model's side the laser sees when the model is turned
// by `yaw` (world axes, model at the origin) and seen along the horizontal
// unit direction `ray`: an orthographic z-buffer of 2 cm cells across the
// ray keeps each cell's nearest points (within 2 cm of its front).
Eigen::Vector3d VisibleCentroid(const cloud::Points& model, double yaw,
                                const Eigen::Vector3d& ray) {
  constexpr double kCell = 0.02;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(ray);
  struct Turned {
    int column, row;
    double depth;
    Eigen::Vector3d q;
  };
  std::vector<Turned> turned;
  turned.reserve(model.size());
  int left = std::numeric_limits<int>::max(), right = std::numeric_limits<int>::min();
  int bottom = left, top = right;
  for (const auto& m : model) {
    const Eigen::Vector3d q = r * m.cast<double>();
    const Turned t{static_cast<int>(std::floor(q.dot(across) / kCell)),
                   static_cast<int>(std::floor(q.z() / kCell)), q.dot(ray), q};
    left = std::min(left, t.column), right = std::max(right, t.column);
    bottom = std::min(bottom, t.row), top = std::max(top, t.row);
    turned.push_back(t);
  }
  if (turned.empty()) return Eigen::Vector3d::Zero();
  const size_t columns = static_cast<size_t>(right - left) + 1;
  std::vector<double> front(columns * (static_cast<size_t>(top - bottom) + 1),
                            std::numeric_limits<double>::infinity());
  const auto cell = [&](const Turned& t) -> double& {
    return front[static_cast<size_t>(t.row - bottom) * columns + (t.column - left)];
  };
  for (const Turned& t : turned) cell(t) = std::min(cell(t), t.depth);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (const Turned& t : turned)
    if (t.depth <= cell(t) + kCell) sum += t.q, ++count;
  return count ? Eigen::Vector3d(sum / count) : Eigen::Vector3d::Zero();
}

// The ICP's correspondence limit after `iterations` shrinks (icp.cc's
// sequence, the same doubles).
double LimitAfter(const IcpOptions& o, int iterations) {
  double limit = o.max_distance;
  for (int k = 0; k < iterations; ++k) limit = std::max(o.min_distance, limit * o.shrink);
  return limit;
}

// The polish moves (object frame, applied as world <- object * move): the
// turns by k * 360 / (turns + 1) degrees about the vertical axis through
// the object's origin, k = 1..turns; the shifts by +-shift metres along
// the object's x and y axes (none for shift 0).
std::vector<Eigen::Isometry3d> TurnMoves(int turns) {
  std::vector<Eigen::Isometry3d> moves;
  for (int k = 1; k <= turns; ++k) {
    Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
    m.linear() = Eigen::AngleAxisd(2 * std::numbers::pi * k / (turns + 1), Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    moves.push_back(m);
  }
  return moves;
}

std::vector<Eigen::Isometry3d> ShiftMoves(double shift) {
  std::vector<Eigen::Isometry3d> moves;
  if (!(shift > 0)) return moves;
  for (int axis = 0; axis < 2; ++axis)
    for (const double sign : {1.0, -1.0}) {
      Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
      m.translation()[axis] = sign * shift;
      moves.push_back(m);
    }
  return moves;
}

// The best fit of the model to one box's data (V-B): upright fits from
// the yaw starts, the best refined; found false when every start failed
// or slid off. score: the data-to-model distance plus the free-space term.
struct Fit {
  bool found = false;
  IcpResult fit;  // pose: world <- object.
  double score = std::numeric_limits<double>::max();
};

absl::StatusOr<Fit> Match(const ClassModel& model, const cloud::Points& data,
                          const RenderedView& view, const LocalizeOptions& o, double radius,
                          const CancelToken& cancel) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double low = std::numeric_limits<double>::max();
  for (const auto& p : data) {
    centroid += p.cast<double>();
    low = std::min<double>(low, p.z());
  }
  centroid /= data.size();
  Eigen::Vector3d ray = centroid - view.world_from_camera.translation();
  ray.z() = 0;
  ray = ray.norm() > 1e-6 ? Eigen::Vector3d(ray.normalized()) : Eigen::Vector3d::UnitX();
  const double floor = std::isfinite(o.floor_height) ? o.floor_height : low;
  // Initial pose per yaw: upright on the floor, turned by the yaw, moved so
  // that the centroid of its side facing the laser lies on the data's
  // centroid (start_at_visible; else the model's centre half its radius
  // behind the data's centroid).
  const auto initial_pose = [&](double yaw) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Vector3d at = centroid + 0.5 * radius * ray;
    if (o.start_at_visible) at = centroid - VisibleCentroid(model.points, yaw, ray);
    at.z() = floor;
    pose.translation() = at;
    return pose;
  };

  // ICP runs data -> model (every data point should lie on the model; the
  // model's hidden side has no data), poses are inverted at the end. Each
  // fit is scored by the mean data-to-model distance capped at the ICP's
  // final limit, plus free_space_weight times that limit times the share
  // of model points the laser saw through (FreeSpaceCheck).
  const auto score = [&](const IcpResult& r, double limit) {
    double s = r.fitness * r.rms + (1 - r.fitness) * limit;
    if (o.free_space_weight > 0)
      s += o.free_space_weight * limit *
           FreeSpaceCheck(model.points, r.pose.inverse(), view, o.free_space_margin,
                          o.free_space_window, model.normals)
               .share();
    return s;
  };
  // One kd-tree of the class model for every alignment (built by Prepare).
  std::unique_ptr<IcpTarget> own_target;
  if (!model.target) own_target = std::make_unique<IcpTarget>(model.points, model.normals);
  const IcpTarget& target = model.target ? *model.target : *own_target;
  // Heights are kept only on a known floor.
  IcpOptions coarse_options = o.coarse, fine_options = o.fine;
  if (!std::isfinite(o.floor_height)) coarse_options.keep_height = fine_options.keep_height = false;
  // The coarse (upright) fits run on at most coarse_points of the data,
  // evenly strided; the fine fits on all of them.
  cloud::Points coarse_data;
  if (o.coarse_points > 0 && data.size() > static_cast<size_t>(o.coarse_points)) {
    const double stride = static_cast<double>(data.size()) / o.coarse_points;
    for (int k = 0; k < o.coarse_points; ++k)
      coarse_data.push_back(data[static_cast<size_t>(k * stride)]);
  }
  const cloud::Points& coarse_source = coarse_data.empty() ? data : coarse_data;
  // Every start runs coarse_prune_after iterations; the coarse_survivors
  // best of them (by score at the limit reached) run the rest.
  const bool prune =
      o.coarse_survivors < o.yaw_starts && o.coarse_prune_after < o.coarse.iterations;
  IcpOptions head = coarse_options;
  if (prune) head.iterations = o.coarse_prune_after;
  struct Start {
    Eigen::Isometry3d initial;
    IcpResult fit;
  };
  std::vector<std::pair<double, Start>> starts;
  for (int k = 0; k < o.yaw_starts; ++k) {
    if (cancel.Cancelled()) return absl::CancelledError("localize cancelled");
    const Eigen::Isometry3d initial = initial_pose(2 * std::numbers::pi * k / o.yaw_starts);
    auto r = Icp(coarse_source, target, initial.inverse(), head, cancel);
    if (!r.ok()) {
      if (r.status().code() == absl::StatusCode::kCancelled) return r.status();
      continue;
    }
    starts.push_back(
        {prune ? score(*r, LimitAfter(o.coarse, r->iterations - 1)) : 0, {initial, *r}});
  }
  if (prune) {
    std::stable_sort(starts.begin(), starts.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    if (starts.size() > static_cast<size_t>(o.coarse_survivors)) starts.resize(o.coarse_survivors);
    // The survivors go on where they stopped (the same limits, so the same
    // fits as one uninterrupted run).
    IcpOptions rest = coarse_options;
    rest.max_distance = LimitAfter(o.coarse, head.iterations);
    rest.iterations = o.coarse.iterations - head.iterations;
    for (auto& [unused, start] : starts) {
      if (start.fit.converged) continue;
      auto r = Icp(coarse_source, target, start.fit.pose, rest, cancel);
      if (!r.ok()) {
        if (r.status().code() == absl::StatusCode::kCancelled) return r.status();
        start.fit.iterations = -1;  // Failed: dropped below.
        continue;
      }
      r->iterations += head.iterations;
      start.fit = *r;
    }
  }
  std::vector<std::pair<double, IcpResult>> coarse;
  for (const auto& [unused, start] : starts) {
    if (start.fit.iterations < 0) continue;
    // A start that slid off the detection (onto a wall or a neighbour) is dropped.
    const Eigen::Vector3d at = start.fit.pose.inverse().translation();
    if ((at - start.initial.translation()).head<2>().norm() > o.max_slide) continue;
    coarse.emplace_back(score(start.fit, o.coarse.min_distance), start.fit);
  }
  if (coarse.empty()) return Fit{};
  // The best few starts are refined; the best refinement wins.
  std::sort(coarse.begin(), coarse.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  IcpResult best = coarse.front().second;
  double best_score = std::numeric_limits<double>::max();
  // A fine ICP from each start; a better score takes over. true: one did.
  const auto refine_from = [&](const std::vector<Eigen::Isometry3d>& starts_to_try,
                               const IcpOptions& options) -> absl::StatusOr<bool> {
    bool improved = false;
    for (const Eigen::Isometry3d& start : starts_to_try) {
      auto r = Icp(data, target, start, options, cancel);
      if (!r.ok()) {
        if (r.status().code() == absl::StatusCode::kCancelled) return r.status();
        continue;
      }
      if (const double sc = score(*r, o.fine.min_distance); sc < best_score)
        best_score = sc, best = *r, improved = true;
    }
    return improved;
  };
  std::vector<Eigen::Isometry3d> refined_starts;
  for (size_t k = 0; k < std::min<size_t>(coarse.size(), o.refined_starts); ++k)
    refined_starts.push_back(coarse[k].second.pose);
  if (auto refined = refine_from(refined_starts, fine_options); !refined.ok())
    return refined.status();
  // Polish: the best fit turned and shifted in its own frame, each refined
  // by the fine ICP; a better score takes over (shifts repeat from it).
  IcpOptions polish_options = fine_options;
  if (o.polish_iterations > 0) polish_options.iterations = o.polish_iterations;
  const auto try_moves = [&](const std::vector<Eigen::Isometry3d>& moves) {
    std::vector<Eigen::Isometry3d> moved;
    for (const Eigen::Isometry3d& move : moves) moved.push_back(move.inverse() * best.pose);
    return refine_from(moved, polish_options);
  };
  if (best_score < std::numeric_limits<double>::max()) {
    if (auto turned = try_moves(TurnMoves(o.polish_turns)); !turned.ok()) return turned.status();
    for (int round = 0; round < o.polish_rounds; ++round) {
      auto shifted = try_moves(ShiftMoves(o.polish_shift));
      if (!shifted.ok()) return shifted.status();
      if (!*shifted) break;
    }
  }
  best.pose = best.pose.inverse();
  return Fit{true, best, best_score};
}

double RadiusOf(const ClassModel& model) {
  return model.radius > 0 ? model.radius : ModelRadius(model.points);
}

// LocalizeBox on a box already cast.
absl::Status LocalizeCast(const ClassModel& model, const cloud::Points& points,
                          const RenderedView& view, const Cast& cast, const LocalizeOptions& o,
                          const CancelToken& cancel, Localized* out, LocalizeTimings* timings) {
  const double radius = RadiusOf(model);
  Clock::time_point t0;
  // The chosen layer first; the box's other layers only while the best fit
  // scores worse than retry_score (an occluder or the background taken
  // for the object).
  cloud::Points data;
  Fit best;
  const size_t layers = std::min<size_t>(cast.intervals.size(), 1 + o.retry_layers);
  for (size_t l = 0; l < layers && (l == 0 || !(best.score <= o.retry_score)); ++l) {
    t0 = Clock::now();
    cloud::Points layer;
    std::vector<int> indices;
    Select(cast, points, l, &layer, &indices);
    timings->raycast_ms += Ms(t0);
    if (l == 0) out->points = static_cast<int>(layer.size()), out->indices = indices;
    if (model.points.empty() || layer.size() < 10) continue;
    t0 = Clock::now();
    auto fit = Match(model, layer, view, o, radius, cancel);
    timings->match_ms += Ms(t0);
    if (!fit.ok()) return fit.status();
    if (fit->found && fit->score < best.score) {
      best = *fit;
      data = std::move(layer);
      out->points = static_cast<int>(data.size());
      out->indices = std::move(indices);
    }
  }
  if (!best.found) return absl::OkStatus();
  const IcpResult& fit = best.fit;
  out->localized = true;
  out->pose = fit.pose;
  out->fitness = fit.fitness;
  out->rms = fit.rms;
  out->free_space = FreeSpaceCheck(model.points, fit.pose, view, o.free_space_margin,
                                   o.free_space_window, model.normals)
                        .share();
  t0 = Clock::now();
  // The model's side the laser sees (its registered points not behind the
  // range image) against the data: both subsampled by neural gas to the
  // same number of points (250, or fewer when either has fewer).
  const Eigen::Vector3d origin = view.world_from_camera.translation();
  cloud::Points visible;
  for (const auto& m : model.points) {
    const Eigen::Vector3d w = fit.pose * m.cast<double>();
    Eigen::Vector2d px;
    if (!view.Project(w, &px, nullptr)) continue;
    const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
    if (u < 0 || v < 0 || u >= view.range.cols || v >= view.range.rows) continue;
    const float drawn = view.range.at<float>(v, u);
    if (drawn > 0 && (w - origin).norm() <= drawn + 0.05) visible.push_back(w.cast<float>());
  }
  const size_t n = std::min({static_cast<size_t>(o.gas.samples), data.size(), visible.size()});
  if (n >= 10) {
    NeuralGasOptions gas = o.gas;
    gas.samples = static_cast<int>(n);
    auto model_samples = NeuralGas(visible, gas);
    gas.seed += 1;
    auto data_samples = NeuralGas(data, gas);
    if (model_samples.ok() && data_samples.ok()) {
      const MatchQuality q = QualityOfSamples(*model_samples, *data_samples);
      out->d = q.d, out->mu = q.mu, out->sigma = q.sigma;
    }
  }
  timings->evaluate_ms += Ms(t0);
  return absl::OkStatus();
}

// The chosen layer's point indices, sorted.
std::vector<int> FirstLayer(const Cast& cast, const cloud::Points& points) {
  cloud::Points layer;
  std::vector<int> indices;
  if (!cast.intervals.empty()) Select(cast, points, 0, &layer, &indices);
  std::sort(indices.begin(), indices.end());
  return indices;
}

size_t SharedCount(const std::vector<int>& a, const std::vector<int>& b) {
  size_t shared = 0;
  for (size_t i = 0, j = 0; i < a.size() && j < b.size();) {
    if (a[i] < b[j])
      ++i;
    else if (b[j] < a[i])
      ++j;
    else
      ++shared, ++i, ++j;
  }
  return shared;
}

}  // namespace

absl::Status LocalizeBox(const ClassModel& model, const cloud::Points& points,
                         const RenderedView& view, const LocalizeOptions& o,
                         const CancelToken& cancel, Localized* out, LocalizeTimings* timings) {
  const auto t0 = Clock::now();
  const Cast cast = CastBox(points, view, out->box, o, 1.5 * RadiusOf(model));
  timings->raycast_ms += Ms(t0);
  return LocalizeCast(model, points, view, cast, o, cancel, out, timings);
}

std::vector<size_t> MatchedWith(const std::vector<Localized>& detections,
                                const std::vector<std::vector<int>>& layers, double share) {
  const size_t count = detections.size();
  std::vector<size_t> order(count), with(count);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return layers[a].size() > layers[b].size(); });
  std::vector<size_t> own;
  for (const size_t k : order) {
    with[k] = k;
    for (const size_t r : own) {
      const size_t smaller = std::min(layers[k].size(), layers[r].size());
      if (share > 0 && detections[r].label == detections[k].label && smaller > 0 &&
          SharedCount(layers[k], layers[r]) >= share * smaller) {
        with[k] = r;
        break;
      }
    }
    if (with[k] == k) own.push_back(k);
  }
  return with;
}

bool Verified(const Localized& l, const LocalizeOptions& o) {
  if (o.verify_min_fitness <= 0 && o.verify_max_free_space >= 1) return true;
  return l.localized && l.fitness >= o.verify_min_fitness &&
         l.free_space <= o.verify_max_free_space;
}

absl::StatusOr<LocalizeResult> Localize(const std::vector<ClassModel>& models,
                                        const cloud::PointCloud& cloud, const LocalizeOptions& o,
                                        const CancelToken& cancel) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  if (models.empty()) return absl::FailedPreconditionError("localize: no class models");
  const auto start = Clock::now();
  LocalizeResult result;
  auto t0 = Clock::now();
  auto views = Render(cloud, o.render, true);
  if (!views.ok()) return views.status();
  result.views = std::move(*views);
  auto points = cloud::ReadPoints(cloud);
  if (!points.ok()) return points.status();
  result.timings.render_ms = Ms(t0);
  t0 = Clock::now();
  // One task per view and class on the detect threads (each search on
  // one thread: the tasks balance better than a search's scales).
  const size_t tasks = result.views.size() * models.size();
  std::vector<absl::StatusOr<std::vector<Detection>>> found(tasks);
  DetectOptions one_thread = o.detect;
  one_thread.threads = 1;
  ForEachIndex(
      tasks,
      [&](size_t k) {
        if (cancel.Cancelled()) {
          found[k] = absl::CancelledError("localize cancelled");
          return;
        }
        const RenderedView& view = result.views[k / models.size()];
        const ClassModel& m = models[k % models.size()];
        found[k] = DetectJoint(m.depth, view.depth8, m.reflectance, view.reflectance8, one_thread);
      },
      o.detect.threads);
  for (size_t k = 0; k < tasks; ++k) {
    if (!found[k].ok()) return found[k].status();
    const ClassModel& m = models[k % models.size()];
    for (const Detection& d : *found[k]) {
      Localized l;
      l.label = m.object.label;
      l.name = m.object.name;
      l.view = static_cast<int>(k / models.size());
      l.box = d.box;
      l.neighbors = d.neighbors;
      result.objects.push_back(l);
    }
  }
  result.timings.detect_ms = Ms(t0);
  if (o.localize) {
    // Detections are independent: `threads` workers take them in turn
    // (the largest data first); each keeps its own timings (summed below,
    // so the stage figures are the work done, not the wall time).
    const size_t count = result.objects.size();
    std::vector<absl::Status> status(count);
    std::vector<LocalizeTimings> spent(count);
    std::vector<const ClassModel*> model_of(count, nullptr);
    std::vector<Cast> casts(count);
    std::vector<std::vector<int>> layers(count);
    ForEachIndex(
        count,
        [&](size_t k) {
          const Localized& l = result.objects[k];
          for (const ClassModel& m : models)
            if (m.object.label == l.label) model_of[k] = &m;
          const auto t = Clock::now();
          casts[k] = CastBox(*points, result.views[l.view], l.box, o, 1.5 * RadiusOf(*model_of[k]));
          layers[k] = FirstLayer(casts[k], *points);
          spent[k].raycast_ms += Ms(t);
        },
        o.threads);
    const std::vector<size_t> with = MatchedWith(result.objects, layers, o.same_object_share);
    std::vector<size_t> own;
    for (size_t k = 0; k < count; ++k)
      if (with[k] == k) own.push_back(k);
    std::stable_sort(own.begin(), own.end(),
                     [&](size_t a, size_t b) { return layers[a].size() > layers[b].size(); });
    ForEachIndex(
        own.size(),
        [&](size_t i) {
          const size_t k = own[i];
          Localized& l = result.objects[k];
          status[k] = LocalizeCast(*model_of[k], *points, result.views[l.view], casts[k], o, cancel,
                                   &l, &spent[k]);
        },
        o.threads);
    for (size_t k = 0; k < count; ++k) {
      if (with[k] == k) continue;
      Localized& l = result.objects[k];
      const Localized seen = l;
      l = result.objects[with[k]];
      l.view = seen.view, l.box = seen.box, l.neighbors = seen.neighbors;
    }
    for (size_t k = 0; k < count; ++k) {
      if (!status[k].ok()) return status[k];
      result.timings.raycast_ms += spent[k].raycast_ms;
      result.timings.match_ms += spent[k].match_ms;
      result.timings.evaluate_ms += spent[k].evaluate_ms;
    }
    std::erase_if(result.objects, [&](const Localized& l) { return !Verified(l, o); });
    result.detections = result.objects;
    // One object seen in two views: keep the better match.
    std::vector<Localized> merged;
    std::vector<Localized> sorted = result.objects;
    std::stable_sort(sorted.begin(), sorted.end(), [](const Localized& a, const Localized& b) {
      if (a.localized != b.localized) return a.localized;
      return a.d < b.d;
    });
    for (const Localized& l : sorted) {
      bool duplicate = false;
      for (const Localized& k : merged)
        duplicate =
            duplicate || (l.localized && k.localized && k.label == l.label &&
                          (k.pose.translation() - l.pose.translation()).norm() < o.merge_distance);
      if (!duplicate) merged.push_back(l);
    }
    result.objects = std::move(merged);
  } else {
    result.detections = result.objects;
  }
  result.timings.total_ms = Ms(start);
  return result;
}

}  // namespace percept::localize
