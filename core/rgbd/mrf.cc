#include "core/rgbd/mrf.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <opencv2/core/utility.hpp>

#include "absl/strings/str_cat.h"
#include "core/rgbd/geometric.h"

namespace percept::rgbd {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr int kL = kNumClasses;

// One frame up to the words: superpixels, features, positions, edges.
struct Prepared {
  Superpixels sp;
  RegionFeatures features;
  std::vector<int32_t> word_a, word_s;
  std::vector<int32_t> word_b;           // baseline_cue: per region, 0..kBaselineWords-1.
  std::vector<int32_t> baseline_labels;  // baseline_cue: per pixel.
  Eigen::Vector4d ground_plane = Eigen::Vector4d::Zero();  // baseline_cue: world frame.
  std::vector<Eigen::Vector2d> position;
  std::vector<std::pair<int, int>> edges;
  std::vector<int> edge_bin;
  std::vector<double> edge_dz;
  StageSeconds seconds;
};

int EdgeBins(const MrfOptions& o) { return o.angle_bins * (o.height_edges ? 3 : 1); }

absl::StatusOr<Prepared> Prepare(const Frame& frame, const MrfOptions& o,
                                 const CancelToken& cancel) {
  Prepared p;
  if (o.baseline_cue) {
    // The baseline on one thread, the superpixels and features on the other.
    absl::StatusOr<Prepared> main = absl::UnknownError("not run");
    absl::StatusOr<GeometricResult> base = absl::UnknownError("not run");
    double base_seconds = 0;
    MrfOptions plain = o;
    plain.baseline_cue = false;
    cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range& range) {
      for (int task = range.start; task < range.end; ++task) {
        if (task == 0) {
          main = Prepare(frame, plain, cancel);
        } else {
          const auto t0 = Clock::now();
          GeometricOptions g;
          if ((o.up.normalized() - Eigen::Vector3d::UnitZ()).norm() > 1e-6) {
            g.estimate_ground = true;
            g.up = o.up;
          }
          base = SegmentGeometric(frame, g, cancel);
          base_seconds = Since(t0);
        }
      }
    });
    if (!main.ok()) return main.status();
    if (!base.ok()) return base.status();
    p = *std::move(main);
    p.seconds.baseline = base_seconds;
    std::vector<std::array<int, kBaselineWords>> votes(p.sp.count,
                                                       std::array<int, kBaselineWords>{});
    const int* region = p.sp.labels.ptr<int>(0);
    for (size_t i = 0; i < base->labels.size(); ++i) {
      const int l = base->labels[i];
      ++votes[region[i]][l >= 0 && l < kNumClasses ? l : kNumClasses];
    }
    for (const auto& v : votes) {
      p.word_b.push_back(static_cast<int32_t>(std::max_element(v.begin(), v.end()) - v.begin()));
    }
    p.baseline_labels = std::move(base->labels);
    p.ground_plane = base->ground_plane;
    return p;
  }
  auto t = Clock::now();
  auto filled = FillDepthHoles(frame, o.holes);
  if (!filled.ok()) return filled.status();
  p.seconds.holes = Since(t);
  if (cancel.Cancelled()) return absl::CancelledError("labeling cancelled");
  t = Clock::now();
  auto sp = Oversegment(filled->frame, o.slic);
  if (!sp.ok()) return sp.status();
  p.sp = *std::move(sp);
  p.seconds.slic = Since(t);
  if (cancel.Cancelled()) return absl::CancelledError("labeling cancelled");
  t = Clock::now();
  auto features = ComputeRegionFeatures(filled->frame, p.sp, o.features);
  if (!features.ok()) return features.status();
  p.features = *std::move(features);
  p.seconds.features = Since(t);

  t = Clock::now();
  const auto& regions = p.sp.regions;
  const Eigen::Vector3d up = o.up.normalized();
  const Eigen::Vector3d eye = frame.camera_to_world.translation();
  std::vector<double> height(regions.size());
  std::vector<Eigen::Vector3d> world_normal(regions.size());
  for (size_t i = 0; i < regions.size(); ++i) {
    const Eigen::Vector3d w = frame.camera_to_world * regions[i].point.cast<double>();
    world_normal[i] = frame.camera_to_world.linear() * regions[i].normal.cast<double>();
    height[i] = up.dot(w);
    if (o.world_positions) {
      const Eigen::Vector3d d = w - eye;
      p.position.emplace_back((d - up.dot(d) * up).norm(), height[i]);
    } else {
      p.position.emplace_back(std::abs(regions[i].centroid.x() - frame.width() / 2.0),
                              regions[i].centroid.y());
    }
  }
  p.edges = p.sp.edges;
  if (o.neighbours_3d) {
    auto near = RegionNeighbours3d(regions, o.neighbour_radius);
    p.edges.insert(p.edges.end(), near.begin(), near.end());
    std::sort(p.edges.begin(), p.edges.end());
    p.edges.erase(std::unique(p.edges.begin(), p.edges.end()), p.edges.end());
  }
  for (const auto& [i, j] : p.edges) {
    const double c = std::clamp(world_normal[i].dot(world_normal[j]), -1.0, 1.0);
    int bin = std::min(o.angle_bins - 1, static_cast<int>(std::acos(c) / M_PI * o.angle_bins));
    if (o.height_edges) {
      const double dh = height[i] - height[j];
      bin = bin * 3 + (dh > o.level_height ? 2 : dh < -o.level_height ? 0 : 1);
    }
    p.edge_bin.push_back(bin);
    p.edge_dz.push_back(regions[i].depth - regions[j].depth);
  }
  p.seconds.energy += Since(t);
  return p;
}

// The bin of the reversed edge (j, i).
int ReverseBin(int bin, const MrfOptions& o) {
  if (!o.height_edges) return bin;
  return (bin / 3) * 3 + (2 - bin % 3);
}

// Pixels of each class inside each region.
std::vector<std::array<int, kL>> RegionClassPixels(const Superpixels& sp,
                                                   const std::vector<int32_t>& truth) {
  std::vector<std::array<int, kL>> counts(sp.count, std::array<int, kL>{});
  const int* labels = sp.labels.ptr<int>(0);
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] >= 0 && truth[i] < kL) ++counts[labels[i]][truth[i]];
  }
  return counts;
}

std::vector<int32_t> Majority(const std::vector<std::array<int, kL>>& counts) {
  std::vector<int32_t> out;
  for (const auto& c : counts) {
    const int best = static_cast<int>(std::max_element(c.begin(), c.end()) - c.begin());
    out.push_back(c[best] > 0 ? best : -1);
  }
  return out;
}

double GaussianCost(const MrfModel& m, int l, const Eigen::Vector2d& g) {
  const Eigen::Vector2d d = g - m.position_mean[l];
  const Eigen::Matrix2d& s = m.position_cov[l];
  return 0.5 * d.dot(s.inverse() * d) + 0.5 * std::log(s.determinant()) + std::log(2 * M_PI);
}

PairwiseEnergy BuildEnergy(const MrfModel& m, const MrfWeights& w, const Prepared& p) {
  const MrfOptions& o = m.options;
  const int words_a = m.appearance.words(), words_s = m.shape.words();
  PairwiseEnergy e;
  e.nodes = p.sp.count;
  e.labels = kL;
  e.unary.resize(static_cast<size_t>(e.nodes) * kL);
  for (int i = 0; i < e.nodes; ++i) {
    for (int l = 0; l < kL; ++l) {
      e.unary[i * kL + l] = w.color * m.appearance_cost[l * words_a + p.word_a[i]] +
                            w.shape * m.shape_cost[l * words_s + p.word_s[i]] +
                            w.geom * GaussianCost(m, l, p.position[i]) + w.prior * m.prior_cost[l];
      const bool biased = !o.baseline_cue || p.word_b[i] == kObject;
      if (l == kObject && biased) e.unary[i * kL + l] -= o.object_bias;
      if (o.baseline_cue) {
        e.unary[i * kL + l] += w.baseline * m.baseline_cost[l * kBaselineWords + p.word_b[i]];
      }
    }
  }
  if (w.normals == 0 && w.depth == 0) return e;
  e.edges = p.edges;
  e.pairwise.resize(e.edges.size() * kL * kL);
  const double inv = 1.0 / (2 * o.depth_sigma * o.depth_sigma);
  for (size_t k = 0; k < e.edges.size(); ++k) {
    const double ez = std::exp(-p.edge_dz[k] * p.edge_dz[k] * inv);
    for (int a = 0; a < kL; ++a) {
      for (int b = 0; b < kL; ++b) {
        const double depth = a == b ? 1 - ez : o.depth_delta + ez;
        e.pairwise[(k * kL + a) * kL + b] =
            w.normals * m.pair_cost[(p.edge_bin[k] * kL + a) * kL + b] + w.depth * depth;
      }
    }
  }
  return e;
}

// Vocabularies and tables from prepared frames (features computed, truth per region).
absl::Status FitModel(std::vector<Prepared>& frames,
                      const std::vector<std::vector<std::array<int, kL>>>& pixels, MrfModel* m) {
  const MrfOptions& o = m->options;
  std::vector<cv::Mat> rows_a, rows_s;
  std::vector<int32_t> classes;
  std::vector<std::vector<int32_t>> region_class;
  for (size_t f = 0; f < frames.size(); ++f) {
    region_class.push_back(Majority(pixels[f]));
    for (int i = 0; i < frames[f].sp.count; ++i) {
      if (region_class[f][i] < 0) continue;
      rows_a.push_back(frames[f].features.appearance.row(i));
      rows_s.push_back(frames[f].features.shape.row(i));
      classes.push_back(region_class[f][i]);
    }
  }
  if (classes.empty()) return absl::InvalidArgumentError("training: no labeled region");
  cv::Mat a, s;
  cv::vconcat(rows_a, a);
  cv::vconcat(rows_s, s);
  auto va = TrainVocabulary(a, classes, kL, o.vocabulary);
  if (!va.ok()) return va.status();
  VocabularyOptions shape_options = o.vocabulary;
  shape_options.seed += 1;
  auto vs = TrainVocabulary(s, classes, kL, shape_options);
  if (!vs.ok()) return vs.status();
  m->appearance = *std::move(va);
  m->shape = *std::move(vs);
  m->regions_trained = static_cast<int>(classes.size());

  const int ka = m->appearance.words(), ks = m->shape.words(), bins = EdgeBins(o);
  std::vector<double> count_a(kL * ka, 0), count_s(kL * ks, 0), prior(kL, 0);
  std::vector<double> count_b(kL * kBaselineWords, 0);
  std::vector<double> pair(static_cast<size_t>(bins) * kL * kL, 0), bin_total(bins, 0);
  std::vector<Eigen::Vector2d> sum(kL, Eigen::Vector2d::Zero());
  std::vector<Eigen::Matrix2d> scatter(kL, Eigen::Matrix2d::Zero());
  for (size_t f = 0; f < frames.size(); ++f) {
    Prepared& p = frames[f];
    p.word_a = Quantize(m->appearance, p.features.appearance);
    p.word_s = Quantize(m->shape, p.features.shape);
    const auto& rc = region_class[f];
    for (int i = 0; i < p.sp.count; ++i) {
      const int l = rc[i];
      if (l < 0) continue;
      ++count_a[l * ka + p.word_a[i]];
      ++count_s[l * ks + p.word_s[i]];
      if (o.baseline_cue) ++count_b[l * kBaselineWords + p.word_b[i]];
      ++prior[l];
      sum[l] += p.position[i];
      scatter[l] += p.position[i] * p.position[i].transpose();
    }
    for (size_t k = 0; k < p.edges.size(); ++k) {
      const int li = rc[p.edges[k].first], lj = rc[p.edges[k].second];
      if (li < 0 || lj < 0) continue;
      const int b = p.edge_bin[k], r = ReverseBin(b, o);
      ++pair[(b * kL + li) * kL + lj];
      ++pair[(r * kL + lj) * kL + li];
      ++bin_total[b];
      ++bin_total[r];
    }
  }
  const double alpha = o.laplace;
  m->appearance_cost.resize(count_a.size());
  m->shape_cost.resize(count_s.size());
  m->prior_cost.resize(kL);
  m->position_mean.resize(kL);
  m->position_cov.resize(kL);
  const double total = std::accumulate(prior.begin(), prior.end(), 0.0);
  // Covariance floor: 1 px^2 in the image, 1 cm^2 in world metres.
  const double floor = o.world_positions ? 1e-4 : 1.0;
  for (int l = 0; l < kL; ++l) {
    for (int w = 0; w < ka; ++w) {
      m->appearance_cost[l * ka + w] =
          -std::log((count_a[l * ka + w] + alpha) / (prior[l] + alpha * ka));
    }
    for (int w = 0; w < ks; ++w) {
      m->shape_cost[l * ks + w] =
          -std::log((count_s[l * ks + w] + alpha) / (prior[l] + alpha * ks));
    }
    m->prior_cost[l] = -std::log((prior[l] + alpha) / (total + alpha * kL));
    if (o.baseline_cue) {
      m->baseline_cost.resize(kL * kBaselineWords);
      for (int w = 0; w < kBaselineWords; ++w) {
        m->baseline_cost[l * kBaselineWords + w] = -std::log(
            (count_b[l * kBaselineWords + w] + alpha) / (prior[l] + alpha * kBaselineWords));
      }
    }
    // A class with fewer than 2 training regions (e.g. no walls on a
    // tabletop) takes the pooled position Gaussian; its prior keeps it rare.
    const bool own = prior[l] >= 2;
    const double n = own ? prior[l] : total;
    const Eigen::Vector2d s1 = own ? sum[l] : Eigen::Vector2d(sum[0] + sum[1] + sum[2]);
    const Eigen::Matrix2d s2 =
        own ? scatter[l] : Eigen::Matrix2d(scatter[0] + scatter[1] + scatter[2]);
    const Eigen::Vector2d mean = s1 / n;
    m->position_mean[l] = mean;
    m->position_cov[l] = s2 / n - mean * mean.transpose() + floor * Eigen::Matrix2d::Identity();
  }
  m->edge_bins = bins;
  m->pair_cost.resize(pair.size());
  for (int b = 0; b < bins; ++b) {
    for (int k = 0; k < kL * kL; ++k) {
      m->pair_cost[b * kL * kL + k] =
          -std::log((pair[b * kL * kL + k] + alpha) / (bin_total[b] + alpha * kL * kL));
    }
  }
  return absl::OkStatus();
}

// Pixel accuracy of the weights on prepared validation frames.
absl::StatusOr<double> Accuracy(const MrfModel& m, const MrfWeights& w,
                                std::vector<Prepared>& frames,
                                const std::vector<std::vector<std::array<int, kL>>>& pixels) {
  double right = 0, all = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    Prepared& p = frames[f];
    p.word_a = Quantize(m.appearance, p.features.appearance);
    p.word_s = Quantize(m.shape, p.features.shape);
    auto r = SolveLpRelaxation(BuildEnergy(m, w, p));
    if (!r.ok()) return r.status();
    for (int i = 0; i < p.sp.count; ++i) {
      for (int l = 0; l < kL; ++l) all += pixels[f][i][l];
      right += pixels[f][i][r->labels[i]];
    }
  }
  return all > 0 ? right / all : 0;
}

absl::StatusOr<MrfWeights> LearnWeights(const MrfModel& m, std::vector<Prepared>& frames,
                                        const std::vector<std::vector<std::array<int, kL>>>& pixels,
                                        const JobContext& job) {
  MrfWeights best = m.options.weights;
  auto score = Accuracy(m, best, frames, pixels);
  if (!score.ok()) return score.status();
  double best_score = *score;
  const double grid[] = {0, 0.5, 1, 2};
  std::vector<double MrfWeights::*> fields = {&MrfWeights::color,   &MrfWeights::shape,
                                              &MrfWeights::geom,    &MrfWeights::prior,
                                              &MrfWeights::normals, &MrfWeights::depth};
  if (m.options.baseline_cue) fields.push_back(&MrfWeights::baseline);
  for (int pass = 0; pass < 1; ++pass) {
    for (auto field : fields) {
      for (double v : grid) {
        if (job.cancel.Cancelled()) return absl::CancelledError("training cancelled");
        MrfWeights trial = best;
        trial.*field = v;
        if (trial.*field == best.*field) continue;
        auto s = Accuracy(m, trial, frames, pixels);
        if (!s.ok()) return s.status();
        if (*s > best_score + 1e-6) best_score = *s, best = trial;
      }
    }
    job.Report("weights", 0.8 + 0.1 * pass, absl::StrCat("validation accuracy ", best_score));
  }
  return best;
}

}  // namespace

absl::Status MrfOptions::Validate() const {
  if (auto st = holes.Validate(); !st.ok()) return st;
  if (auto st = slic.Validate(); !st.ok()) return st;
  if (auto st = features.Validate(); !st.ok()) return st;
  if (auto st = vocabulary.Validate(); !st.ok()) return st;
  for (auto [name, v] : {std::pair{"weights.color", weights.color},
                         {"weights.shape", weights.shape},
                         {"weights.geom", weights.geom},
                         {"weights.prior", weights.prior},
                         {"weights.normals", weights.normals},
                         {"weights.depth", weights.depth},
                         {"weights.baseline", weights.baseline}}) {
    if (!(v >= 0) || !std::isfinite(v)) {
      return absl::InvalidArgumentError(absl::StrCat(name, ": must be finite and >= 0"));
    }
  }
  if (!(depth_delta >= 0)) return absl::InvalidArgumentError("depth_delta: must be >= 0");
  if (!(depth_sigma > 0)) return absl::InvalidArgumentError("depth_sigma: must be > 0");
  if (angle_bins < 1 || angle_bins > 90) {
    return absl::InvalidArgumentError("angle_bins: must be in [1, 90]");
  }
  if (!(laplace > 0)) return absl::InvalidArgumentError("laplace: must be > 0");
  if (!(unknown_below >= 0 && unknown_below <= 1)) {
    return absl::InvalidArgumentError("unknown_below: must be in [0, 1]");
  }
  if (!(neighbour_radius > 0)) return absl::InvalidArgumentError("neighbour_radius: must be > 0");
  if (!up.allFinite() || !(up.norm() > 0))
    return absl::InvalidArgumentError("up: must be non-zero");
  if (!(level_height >= 0)) return absl::InvalidArgumentError("level_height: must be >= 0");
  if (!std::isfinite(object_bias)) return absl::InvalidArgumentError("object_bias: must be finite");
  if (refine_from_baseline && !baseline_cue) {
    return absl::InvalidArgumentError("refine_from_baseline: needs baseline_cue");
  }
  if (!(refine_ground_height >= 0) || !(refine_wall_distance >= 0)) {
    return absl::InvalidArgumentError("refine_ground_height, refine_wall_distance: must be >= 0");
  }
  if (!(validation_share > 0 && validation_share < 1)) {
    return absl::InvalidArgumentError("validation_share: must be in (0, 1)");
  }
  return absl::OkStatus();
}

absl::StatusOr<MrfModel> TrainMrf(const std::vector<LabeledFrame>& frames, const MrfOptions& o,
                                  const JobContext& job) {
  if (auto st = o.Validate(); !st.ok()) return st;
  if (frames.empty()) return absl::InvalidArgumentError("training: no frames");
  std::vector<Prepared> prepared;
  std::vector<std::vector<std::array<int, kL>>> pixels;
  for (size_t f = 0; f < frames.size(); ++f) {
    const auto& lf = frames[f];
    const size_t n = static_cast<size_t>(lf.frame.width()) * lf.frame.height();
    if (lf.truth.size() != n) {
      return absl::InvalidArgumentError(absl::StrCat(
          "training frame ", lf.source, ": ", lf.truth.size(), " labels for ", n, " pixels"));
    }
    auto p = Prepare(lf.frame, o, job.cancel);
    if (!p.ok()) {
      return absl::Status(p.status().code(),
                          absl::StrCat("training frame ", lf.source, ": ", p.status().message()));
    }
    pixels.push_back(RegionClassPixels(p->sp, lf.truth));
    prepared.push_back(*std::move(p));
    job.Report("features", 0.6 * (f + 1) / frames.size());
  }
  MrfModel m;
  m.options = o;
  if (o.learn_weights && prepared.size() >= 2) {
    const size_t validation =
        std::clamp<size_t>(static_cast<size_t>(std::round(o.validation_share * prepared.size())), 1,
                           prepared.size() - 1);
    std::vector<Prepared> fit(prepared.begin(), prepared.end() - validation);
    std::vector<Prepared> held(prepared.end() - validation, prepared.end());
    std::vector<std::vector<std::array<int, kL>>> fit_px(pixels.begin(), pixels.end() - validation);
    std::vector<std::vector<std::array<int, kL>>> held_px(pixels.end() - validation, pixels.end());
    MrfModel partial;
    partial.options = o;
    if (auto st = FitModel(fit, fit_px, &partial); !st.ok()) return st;
    job.Report("weights", 0.7, "coordinate search on the validation frames");
    auto w = LearnWeights(partial, held, held_px, job);
    if (!w.ok()) return w.status();
    m.options.weights = *w;
  }
  if (auto st = FitModel(prepared, pixels, &m); !st.ok()) return st;
  job.Report("done", 1.0);
  return m;
}

namespace {

Eigen::Vector3d WorldPoint(const Frame& frame, size_t pixel) {
  const cv::Vec3f q = frame.points.at<cv::Vec3f>(static_cast<int>(pixel));
  return frame.camera_to_world * Eigen::Vector3d(q[0], q[1], q[2]);
}

// Per region: the plane (unit normal, offset) of its pixels the baseline
// calls wall, or a zero normal with fewer than 10.
std::vector<Eigen::Vector4d> BaselineWallPlanes(const Prepared& p, const Frame& frame) {
  std::vector<Eigen::Vector3d> sum(p.sp.count, Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> outer(p.sp.count, Eigen::Matrix3d::Zero());
  std::vector<int> count(p.sp.count, 0);
  const int* region = p.sp.labels.ptr<int>(0);
  for (size_t i = 0; i < p.baseline_labels.size(); ++i) {
    if (p.baseline_labels[i] != kWall) continue;
    const Eigen::Vector3d x = WorldPoint(frame, i);
    if (!x.allFinite()) continue;
    sum[region[i]] += x;
    outer[region[i]] += x * x.transpose();
    ++count[region[i]];
  }
  std::vector<Eigen::Vector4d> planes(p.sp.count, Eigen::Vector4d::Zero());
  for (int r = 0; r < p.sp.count; ++r) {
    if (count[r] < 10) continue;
    const Eigen::Vector3d mean = sum[r] / count[r];
    const Eigen::Matrix3d cov = outer[r] / count[r] - mean * mean.transpose();
    const Eigen::Vector3d n =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
    planes[r] << n, -n.dot(mean);
  }
  return planes;
}

// refine_from_baseline (mrf.h): the pixels of wall and ground regions that
// the baseline calls object and that lie off the region's surface.
void RefineFromBaseline(const MrfOptions& o, const Prepared& p, const Frame& frame,
                        MrfLabeling* out) {
  const std::vector<Eigen::Vector4d> walls = BaselineWallPlanes(p, frame);
  const Eigen::Vector3d up = p.ground_plane.head<3>();
  for (size_t i = 0; i < out->labels.size(); ++i) {
    const int32_t label = out->labels[i];
    if (p.baseline_labels[i] != kObject || (label != kWall && label != kGround)) continue;
    const Eigen::Vector3d x = WorldPoint(frame, i);
    if (!x.allFinite()) continue;
    const int r = out->segments[i];
    const bool off =
        label == kGround
            ? up.dot(x) + p.ground_plane[3] > o.refine_ground_height * up.norm()
            : walls[r].head<3>().squaredNorm() > 0 &&
                  std::abs(walls[r].head<3>().dot(x) + walls[r][3]) > o.refine_wall_distance;
    if (!off) continue;
    out->labels[i] = kObject;
    out->confidence[i] = static_cast<float>(out->region_confidence[r][kObject]);
  }
}

absl::StatusOr<MrfLabeling> LabelPrepared(const MrfModel& m, const Prepared& p,
                                          const MrfWeights& weights, const Frame& frame,
                                          const CancelToken& cancel) {
  MrfLabeling out;
  out.seconds = p.seconds;
  auto t = Clock::now();
  const PairwiseEnergy energy = BuildEnergy(m, weights, p);
  out.seconds.energy += Since(t);
  if (cancel.Cancelled()) return absl::CancelledError("labeling cancelled");
  t = Clock::now();
  auto lp = SolveLpRelaxation(energy, cancel);
  if (!lp.ok()) return lp.status();
  out.seconds.inference = Since(t);
  out.regions = p.sp.count;
  out.integral = lp->integral;
  out.lp_nodes = lp->lp_nodes;
  out.lower_bound = lp->lower_bound;
  out.energy = lp->energy;
  std::vector<int32_t> region_label(out.regions);
  std::vector<float> region_conf(out.regions);
  for (int i = 0; i < out.regions; ++i) {
    std::array<double, kL> phi;
    for (int l = 0; l < kL; ++l) phi[l] = lp->marginals[i * kL + l];
    out.region_confidence.push_back(phi);
    const int best = lp->labels[i];
    region_conf[i] = static_cast<float>(phi[best]);
    region_label[i] = phi[best] < m.options.unknown_below ? -1 : best;
  }
  const size_t n = static_cast<size_t>(frame.width()) * frame.height();
  out.labels.resize(n);
  out.confidence.resize(n);
  out.segments.resize(n);
  const int* labels = p.sp.labels.ptr<int>(0);
  for (size_t i = 0; i < n; ++i) {
    out.segments[i] = labels[i];
    out.labels[i] = region_label[labels[i]];
    out.confidence[i] = region_conf[labels[i]];
  }
  if (m.options.refine_from_baseline) RefineFromBaseline(m.options, p, frame, &out);
  return out;
}

absl::StatusOr<Prepared> PrepareWithWords(const MrfModel& m, const Frame& frame,
                                          const CancelToken& cancel) {
  if (auto st = ValidateModel(m); !st.ok()) return st;
  auto p = Prepare(frame, m.options, cancel);
  if (!p.ok()) return p.status();
  const auto t = Clock::now();
  p->word_a = Quantize(m.appearance, p->features.appearance);
  p->word_s = Quantize(m.shape, p->features.shape);
  if (p->word_a.size() != static_cast<size_t>(p->sp.count) ||
      p->word_s.size() != static_cast<size_t>(p->sp.count)) {
    return absl::InvalidArgumentError("model: vocabulary dimensions differ from the features");
  }
  p->seconds.words = Since(t);
  return p;
}

}  // namespace

absl::StatusOr<MrfLabeling> LabelMrf(const MrfModel& m, const Frame& frame,
                                     const CancelToken& cancel, const MrfWeights* weights) {
  auto p = PrepareWithWords(m, frame, cancel);
  if (!p.ok()) return p.status();
  return LabelPrepared(m, *p, weights ? *weights : m.options.weights, frame, cancel);
}

absl::StatusOr<std::vector<MrfLabeling>> LabelMrfSweep(const MrfModel& m, const Frame& frame,
                                                       const std::vector<MrfWeights>& weights,
                                                       const CancelToken& cancel) {
  auto p = PrepareWithWords(m, frame, cancel);
  if (!p.ok()) return p.status();
  std::vector<MrfLabeling> out;
  for (const auto& w : weights) {
    auto r = LabelPrepared(m, *p, w, frame, cancel);
    if (!r.ok()) return r.status();
    out.push_back(*std::move(r));
  }
  return out;
}

absl::Status ValidateModel(const MrfModel& m) {
  if (auto st = m.options.Validate(); !st.ok()) return st;
  const int ka = m.appearance.words(), ks = m.shape.words();
  if (ka < 1 || ks < 1 || m.appearance.dim() != kAppearanceDim || m.shape.dim() != kShapeDim ||
      m.appearance.codebook.type() != CV_32F || m.shape.codebook.type() != CV_32F) {
    return absl::InvalidArgumentError("model: vocabularies missing or of the wrong dimension");
  }
  if (m.appearance_cost.size() != static_cast<size_t>(kL) * ka ||
      m.shape_cost.size() != static_cast<size_t>(kL) * ks || m.prior_cost.size() != kL ||
      m.position_mean.size() != kL || m.position_cov.size() != kL ||
      m.edge_bins != EdgeBins(m.options) ||
      m.baseline_cost.size() != (m.options.baseline_cue ? size_t{kL} * kBaselineWords : 0) ||
      m.pair_cost.size() != static_cast<size_t>(m.edge_bins) * kL * kL) {
    return absl::InvalidArgumentError("model: table sizes disagree with the options");
  }
  auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  if (!finite(m.appearance_cost) || !finite(m.shape_cost) || !finite(m.prior_cost) ||
      !finite(m.pair_cost) || !finite(m.baseline_cost)) {
    return absl::InvalidArgumentError("model: non-finite cost");
  }
  for (int l = 0; l < kL; ++l) {
    if (!m.position_mean[l].allFinite() || !m.position_cov[l].allFinite() ||
        !(m.position_cov[l].determinant() > 0)) {
      return absl::InvalidArgumentError("model: position Gaussian not positive definite");
    }
  }
  return absl::OkStatus();
}

}  // namespace percept::rgbd
