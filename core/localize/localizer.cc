#include "core/localize/localizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>

#define PCL_NO_PRECOMPILE
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include "absl/strings/str_cat.h"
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
  return absl::OkStatus();
}

absl::Status LocalizeBox(const ClassModel& model, const cloud::Points& points,
                         const RenderedView& view, const LocalizeOptions& o,
                         const CancelToken& cancel, Localized* out, LocalizeTimings* timings) {
  auto t0 = Clock::now();
  // The points cast into the box, less the floor; the object is the
  // nearest surface: ranges from its front (the 10th percentile) to
  // depth_margin behind it.
  cloud::Points candidates;
  std::vector<int> candidate_index;
  std::vector<double> ranges;
  const Eigen::Vector3d origin = view.world_from_camera.translation();
  for (int i : PointsInBox(points, view, out->box, 0)) {
    const Eigen::Vector3f& p = points[i];
    if (std::isfinite(o.floor_height) && p.z() < o.floor_height + 0.03) continue;
    candidates.push_back(p);
    candidate_index.push_back(i);
    ranges.push_back((p.cast<double>() - origin).norm());
  }
  cloud::Points data;
  out->indices.clear();
  if (!ranges.empty()) {
    std::vector<double> sorted = ranges;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 10, sorted.end());
    const double front = sorted[sorted.size() / 10];
    for (size_t k = 0; k < candidates.size(); ++k)
      if (ranges[k] >= front - 0.1 && ranges[k] <= front + o.depth_margin) {
        data.push_back(candidates[k]);
        out->indices.push_back(candidate_index[k]);
      }
  }
  out->points = static_cast<int>(data.size());
  timings->raycast_ms += Ms(t0);
  if (model.points.empty() || data.size() < 10) return absl::OkStatus();
  t0 = Clock::now();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double low = std::numeric_limits<double>::max();
  for (const auto& p : data) {
    centroid += p.cast<double>();
    low = std::min<double>(low, p.z());
  }
  centroid /= data.size();
  double radius = 0;  // Of the model about its vertical axis.
  {
    std::vector<double> r;
    for (const auto& p : model.points) r.push_back(p.head<2>().norm());
    std::nth_element(r.begin(), r.begin() + r.size() * 9 / 10, r.end());
    radius = r[r.size() * 9 / 10];
  }
  Eigen::Vector3d ray = centroid - view.world_from_camera.translation();
  ray.z() = 0;
  if (ray.norm() > 1e-6) ray.normalize();
  Eigen::Vector3d start = centroid + 0.5 * radius * ray;
  start.z() = std::isfinite(o.floor_height) ? o.floor_height : low;

  // ICP runs data -> model (every data point should lie on the model; the
  // model's hidden side has no data), poses are inverted at the end. Each
  // start is scored by the mean data-to-model distance, capped at 10 cm.
  const auto score = [](const IcpResult& r, double limit) {
    return r.fitness * r.rms + (1 - r.fitness) * limit;
  };
  // One kd-tree of the class model for every alignment of this detection.
  const IcpTarget target(model.points);
  std::vector<std::pair<double, IcpResult>> coarse;
  for (int k = 0; k < o.yaw_starts; ++k) {
    if (cancel.Cancelled()) return absl::CancelledError("localize cancelled");
    Eigen::Isometry3d initial = Eigen::Isometry3d::Identity();
    initial.linear() =
        Eigen::AngleAxisd(2 * std::numbers::pi * k / o.yaw_starts, Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    initial.translation() = start;
    auto r = Icp(data, target, initial.inverse(), o.coarse, cancel);
    if (!r.ok()) {
      if (r.status().code() == absl::StatusCode::kCancelled) return r.status();
      continue;
    }
    // A start that slid off the detection (onto a wall or a neighbour) is dropped.
    const Eigen::Vector3d at = r->pose.inverse().translation();
    if ((at - start).head<2>().norm() > o.max_slide) continue;
    coarse.emplace_back(score(*r, o.coarse.min_distance), *r);
  }
  if (coarse.empty()) {
    timings->match_ms += Ms(t0);
    return absl::OkStatus();
  }
  // The best few starts are refined; the best refinement wins.
  std::sort(coarse.begin(), coarse.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  IcpResult best = coarse.front().second;
  double best_score = std::numeric_limits<double>::max();
  for (size_t k = 0; k < std::min<size_t>(coarse.size(), o.refined_starts); ++k) {
    auto fine = Icp(data, target, coarse[k].second.pose, o.fine, cancel);
    if (!fine.ok()) {
      if (fine.status().code() == absl::StatusCode::kCancelled) return fine.status();
      continue;
    }
    if (const double sc = score(*fine, o.fine.min_distance); sc < best_score)
      best_score = sc, best = *fine;
  }
  best.pose = best.pose.inverse();
  timings->match_ms += Ms(t0);
  out->localized = true;
  out->pose = best.pose;
  out->fitness = best.fitness;
  out->rms = best.rms;
  t0 = Clock::now();
  // The model's side the laser sees (its registered points not behind the
  // range image) against the data: both subsampled by neural gas to the
  // same number of points (250, or fewer when either has fewer).
  cloud::Points visible;
  for (const auto& m : model.points) {
    const Eigen::Vector3d w = best.pose * m.cast<double>();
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
  for (size_t v = 0; v < result.views.size(); ++v) {
    for (const ClassModel& m : models) {
      if (cancel.Cancelled()) return absl::CancelledError("localize cancelled");
      auto found = DetectJoint(m.depth, result.views[v].depth8, m.reflectance,
                               result.views[v].reflectance8, o.detect);
      if (!found.ok()) return found.status();
      for (const Detection& d : *found) {
        Localized l;
        l.label = m.object.label;
        l.name = m.object.name;
        l.view = static_cast<int>(v);
        l.box = d.box;
        l.neighbors = d.neighbors;
        result.objects.push_back(l);
      }
    }
  }
  result.timings.detect_ms = Ms(t0);
  if (o.localize) {
    for (Localized& l : result.objects) {
      const ClassModel* model = nullptr;
      for (const ClassModel& m : models)
        if (m.object.label == l.label) model = &m;
      if (absl::Status s =
              LocalizeBox(*model, *points, result.views[l.view], o, cancel, &l, &result.timings);
          !s.ok())
        return s;
    }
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
  }
  result.timings.total_ms = Ms(start);
  return result;
}

}  // namespace percept::localize
