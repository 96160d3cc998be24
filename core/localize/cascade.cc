#include "core/localize/cascade.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <random>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace percept::localize {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Runs fn(begin, end) over [0, n) split into `threads` contiguous chunks.
void ParallelFor(size_t n, int threads, const std::function<void(size_t, size_t)>& fn) {
  const size_t t = std::clamp<size_t>(threads, 1, std::max<size_t>(1, n));
  if (t <= 1) {
    fn(0, n);
    return;
  }
  std::vector<std::thread> pool;
  const size_t chunk = (n + t - 1) / t;
  for (size_t i = 0; i < t; ++i) {
    const size_t begin = std::min(n, i * chunk), end = std::min(n, begin + chunk);
    if (begin < end) pool.emplace_back(fn, begin, end);
  }
  for (auto& th : pool) th.join();
}

// Feature values of every sample for a set of features, presorted.
struct ValueTable {
  size_t n = 0;
  std::vector<float> values;     // [feature][sample]
  std::vector<uint32_t> sorted;  // [feature][rank] -> sample, ascending value.

  void Build(const std::vector<IntegralImages>& samples, const std::vector<float>& norms,
             const std::vector<HaarFeature>& features, int threads) {
    n = samples.size();
    values.assign(features.size() * n, 0.f);
    sorted.resize(features.size() * n);
    ParallelFor(features.size(), threads, [&](size_t begin, size_t end) {
      for (size_t k = begin; k < end; ++k) {
        float* v = &values[k * n];
        for (size_t i = 0; i < n; ++i)
          v[i] = RawFeatureValue(samples[i], features[k], 0, 0) * norms[i];
        uint32_t* s = &sorted[k * n];
        std::iota(s, s + n, 0u);
        std::sort(s, s + n, [v](uint32_t a, uint32_t b) { return v[a] < v[b]; });
      }
    });
  }
  float value(size_t k, size_t i) const { return values[k * n + i]; }
};

struct Split {
  double gain = 0;
  int feature = -1;
  float threshold = 0;
};

double LeafScore(double pos, double neg, SplitCriterion c) {
  const double w = pos + neg;
  if (w <= 0) return 0;
  if (c == SplitCriterion::kSquaredError) return (pos - neg) * (pos - neg) / w;  // SSE reduction.
  return -std::min(pos, neg);                                                    // -misclassified.
}

// Best split of the samples in `leaf` over all features.
Split BestSplit(const ValueTable& table, size_t num_features, const std::vector<int>& node_of,
                int leaf, const std::vector<double>& w, const std::vector<int>& y,
                SplitCriterion criterion, int threads) {
  double total_pos = 0, total_neg = 0;
  for (size_t i = 0; i < table.n; ++i) {
    if (node_of[i] != leaf) continue;
    (y[i] > 0 ? total_pos : total_neg) += w[i];
  }
  const double parent = LeafScore(total_pos, total_neg, criterion);
  std::vector<Split> best(std::max(1, threads));
  const size_t t = best.size();
  const size_t chunk = (num_features + t - 1) / t;
  std::vector<std::thread> pool;
  for (size_t c = 0; c < t; ++c) {
    pool.emplace_back([&, c] {
      Split& b = best[c];
      const size_t begin = std::min(num_features, c * chunk),
                   end = std::min(num_features, begin + chunk);
      for (size_t k = begin; k < end; ++k) {
        const uint32_t* s = &table.sorted[k * table.n];
        const float* v = &table.values[k * table.n];
        double lp = 0, ln = 0;
        float prev = 0;
        bool any = false;
        for (size_t r = 0; r < table.n; ++r) {
          const uint32_t i = s[r];
          if (node_of[i] != leaf) continue;
          if (any && v[i] > prev) {
            const double gain = LeafScore(lp, ln, criterion) +
                                LeafScore(total_pos - lp, total_neg - ln, criterion) - parent;
            if (gain > b.gain + 1e-12) b = {gain, static_cast<int>(k), 0.5f * (prev + v[i])};
          }
          (y[i] > 0 ? lp : ln) += w[i];
          prev = v[i];
          any = true;
        }
      }
    });
  }
  for (auto& th : pool) th.join();
  Split out;
  for (const Split& b : best)
    if (b.feature >= 0 && b.gain > out.gain) out = b;
  return out;
}

// One CART by greedy best-first splitting; fills h[i] with its output.
Tree FitTree(const ValueTable& table, const std::vector<HaarFeature>& features,
             const std::vector<double>& w, const std::vector<int>& y, int splits,
             SplitCriterion criterion, int threads, std::vector<double>* h) {
  const size_t n = table.n;
  // Leaves under construction: id -> (parent node, is right child), -1 root.
  struct Leaf {
    int parent = -1;
    bool right = false;
    Split split;
  };
  std::vector<Leaf> leaves(1);
  std::vector<int> node_of(n, 0);
  std::vector<TreeNode> nodes;
  leaves[0].split = BestSplit(table, features.size(), node_of, 0, w, y, criterion, threads);
  for (int s = 0; s < splits; ++s) {
    int chosen = -1;
    for (size_t l = 0; l < leaves.size(); ++l)
      if (leaves[l].split.feature >= 0 &&
          (chosen < 0 || leaves[l].split.gain > leaves[chosen].split.gain))
        chosen = static_cast<int>(l);
    if (chosen < 0) break;
    const Split split = leaves[chosen].split;
    const int node = static_cast<int>(nodes.size());
    nodes.push_back({split.feature, split.threshold, 0, 0});
    if (leaves[chosen].parent >= 0) {
      TreeNode& p = nodes[leaves[chosen].parent];
      (leaves[chosen].right ? p.right : p.left) = node;
    }
    const int right_id = static_cast<int>(leaves.size());
    leaves.push_back({node, true, {}});
    leaves[chosen] = {node, false, {}};
    for (size_t i = 0; i < n; ++i)
      if (node_of[i] == chosen && table.value(split.feature, i) >= split.threshold)
        node_of[i] = right_id;
    if (s + 1 < splits) {
      leaves[chosen].split =
          BestSplit(table, features.size(), node_of, chosen, w, y, criterion, threads);
      leaves[right_id].split =
          BestSplit(table, features.size(), node_of, right_id, w, y, criterion, threads);
    }
  }
  Tree tree;
  std::vector<double> pos(leaves.size(), 0), neg(leaves.size(), 0);
  for (size_t i = 0; i < n; ++i) (y[i] > 0 ? pos : neg)[node_of[i]] += w[i];
  if (nodes.empty()) {  // No split separates anything: a constant.
    nodes.push_back({0, std::numeric_limits<float>::max(), 0, -1});
    tree.nodes = nodes;
    const double total = pos[0] + neg[0];
    const float value = total > 0 ? static_cast<float>((pos[0] - neg[0]) / total) : 0.f;
    tree.leaves = {value, value};
  } else {
    tree.nodes = nodes;
    tree.leaves.resize(leaves.size());
    for (size_t l = 0; l < leaves.size(); ++l) {
      const double total = pos[l] + neg[l];
      tree.leaves[l] = total > 0 ? static_cast<float>((pos[l] - neg[l]) / total) : 0.f;
      TreeNode& p = tree.nodes[leaves[l].parent];
      (leaves[l].right ? p.right : p.left) = -static_cast<int>(l);
    }
  }
  h->resize(n);
  for (size_t i = 0; i < n; ++i) (*h)[i] = tree.leaves[node_of[i]];
  return tree;
}

std::vector<float> Norms(const std::vector<IntegralImages>& samples) {
  std::vector<float> norms;
  for (const auto& s : samples)
    norms.push_back(VarianceNormFactor(s, 0, 0, s.width(), s.height(), nullptr));
  return norms;
}

// The Gentle AdaBoost loop shared by Boost and the stage trainer: calls
// after_round(stage_sums) and stops when it returns true.
Stage GentleBoost(const ValueTable& table, const std::vector<HaarFeature>& features,
                  const std::vector<int>& y, int max_rounds, int splits, SplitCriterion criterion,
                  int threads, const std::function<bool(const std::vector<double>&)>& after_round) {
  const size_t n = y.size();
  std::vector<double> w(n, 1.0 / n), sums(n, 0), h;
  Stage stage;
  for (int t = 0; t < max_rounds; ++t) {
    stage.trees.push_back(FitTree(table, features, w, y, splits, criterion, threads, &h));
    double total = 0;
    for (size_t i = 0; i < n; ++i) {
      sums[i] += h[i];
      w[i] *= std::exp(-y[i] * h[i]);
      total += w[i];
    }
    for (double& wi : w) wi /= total;
    if (after_round(sums)) break;
  }
  return stage;
}

// Remaps the trees' feature indices from `subset` positions to
// positions in cascade->features (adding the features used).
void AdoptStage(Stage stage, const std::vector<HaarFeature>& subset, std::map<int, int>* global_of,
                const std::vector<int>& subset_global, Cascade* cascade) {
  for (Tree& tree : stage.trees)
    for (TreeNode& node : tree.nodes) {
      const int g = subset_global[node.feature];
      auto it = global_of->find(g);
      if (it == global_of->end()) {
        it = global_of->emplace(g, static_cast<int>(cascade->features.size())).first;
        cascade->features.push_back(subset[node.feature]);
      }
      node.feature = it->second;
    }
  cascade->stages.push_back(std::move(stage));
}

struct Candidate {
  size_t image = 0;
  int scale = 0, x = 0, y = 0;
};

// Windows of the negative images that the cascade accepts, at most
// `need`, scanning the images in a random order; `scanned` counts every
// window with enough contrast that was tested.
std::vector<IntegralImages> Bootstrap(const Cascade& cascade,
                                      const std::vector<NegativeImage>& negatives, size_t need,
                                      const TrainOptions& o, std::mt19937_64& rng,
                                      double* scanned_out, double* passed_out) {
  std::vector<size_t> order(negatives.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  const size_t cap = std::max<size_t>(1, need / 16);  // Per image, for variety.
  std::vector<IntegralImages> out;
  double scanned = 0, passed = 0;
  const int batch = std::max(1, o.threads);
  for (size_t b = 0; b < order.size() && out.size() < need; b += batch) {
    const size_t end = std::min(order.size(), b + batch);
    std::vector<std::vector<IntegralImages>> found(end - b);
    std::vector<double> counts(end - b, 0), passes(end - b, 0);
    std::vector<uint64_t> seeds(end - b);
    for (auto& s : seeds) s = rng();
    ParallelFor(end - b, o.threads, [&](size_t begin, size_t stop) {
      for (size_t j = begin; j < stop; ++j) {
        const NegativeImage& neg = negatives[order[b + j]];
        std::mt19937_64 local(seeds[j]);
        std::vector<std::pair<cv::Mat, cv::Point>> kept;  // Reservoir of accepted windows.
        size_t seen = 0;
        for (double factor = 1;; factor *= o.scale_factor) {
          const float f = static_cast<float>(factor);
          const cv::Size size(cvRound(neg.image.cols / f), cvRound(neg.image.rows / f));
          if (size.width < cascade.width + 1 || size.height < cascade.height + 1) break;
          cv::Mat scaled;
          if (size == neg.image.size()) {
            scaled = neg.image;
          } else {
            cv::resize(neg.image, scaled, size, 0, 0, cv::INTER_LINEAR_EXACT);
          }
          const IntegralImages ii = IntegralImages::Of(scaled);
          const int step = f >= 2 ? 1 : 2;
          for (int y = 0; y + cascade.height <= scaled.rows; y += step)
            for (int x = 0; x + cascade.width <= scaled.cols; x += step) {
              const cv::Rect original(cvRound(x * f), cvRound(y * f), cvRound(cascade.width * f),
                                      cvRound(cascade.height * f));
              bool overlaps = false;
              for (const cv::Rect& e : neg.exclude)
                overlaps =
                    overlaps || (original & e).area() > 0.2 * std::min(original.area(), e.area());
              if (overlaps) continue;
              bool contrast = false;
              VarianceNormFactor(ii, x, y, cascade.width, cascade.height, &contrast);
              if (!contrast) continue;
              counts[j] += 1;
              if (!cascade.Detects(ii, x, y)) continue;
              passes[j] += 1;
              ++seen;
              const cv::Mat patch = scaled(cv::Rect(x, y, cascade.width, cascade.height));
              if (kept.size() < cap) {
                kept.emplace_back(patch.clone(), cv::Point(x, y));
              } else if (const size_t r = local() % seen; r < cap) {
                kept[r] = {patch.clone(), cv::Point(x, y)};
              }
            }
        }
        for (auto& k : kept) found[j].push_back(IntegralImages::Of(k.first));
      }
    });
    for (size_t j = 0; j < found.size(); ++j) {
      scanned += counts[j];
      passed += passes[j];
      for (auto& s : found[j])
        if (out.size() < need) out.push_back(std::move(s));
    }
  }
  *scanned_out = scanned;
  *passed_out = passed;
  return out;
}

}  // namespace

float Tree::Evaluate(const IntegralImages& ii, const std::vector<HaarFeature>& features, int ox,
                     int oy, float norm) const {
  int idx = 0;
  do {
    const TreeNode& node = nodes[idx];
    const float value = RawFeatureValue(ii, features[node.feature], ox, oy) * norm;
    idx = value < node.threshold ? node.left : node.right;
  } while (idx > 0);
  return leaves[-idx];
}

absl::Status Cascade::Validate() const {
  if (width < 3 || height < 3 || width > 512 || height > 512)
    return absl::InvalidArgumentError(absl::StrCat("cascade '", name, "': window size ", width, "x",
                                                   height, " must be within [3, 512]"));
  if (stages.empty())
    return absl::InvalidArgumentError(absl::StrCat("cascade '", name, "' has no stages"));
  for (size_t f = 0; f < features.size(); ++f) {
    const HaarFeature& feature = features[f];
    for (const HaarRect& r : feature.rects) {
      if (r.weight == 0 && r.w == 0 && r.h == 0) continue;
      const bool fits =
          feature.tilted
              ? r.x - r.h >= 0 && r.x + r.w <= width && r.y >= 0 && r.y + r.w + r.h <= height
              : r.x >= 0 && r.y >= 0 && r.x + r.w <= width && r.y + r.h <= height;
      if (r.w <= 0 || r.h <= 0 || !fits)
        return absl::InvalidArgumentError(absl::StrCat("cascade '", name, "': feature ", f,
                                                       " has a rect outside the ", width, "x",
                                                       height, " window"));
    }
  }
  for (size_t s = 0; s < stages.size(); ++s) {
    if (stages[s].trees.empty())
      return absl::InvalidArgumentError(
          absl::StrCat("cascade '", name, "': stage ", s, " has no trees"));
    for (size_t t = 0; t < stages[s].trees.size(); ++t) {
      const Tree& tree = stages[s].trees[t];
      const std::string where = absl::StrCat("cascade '", name, "': stage ", s, " tree ", t);
      if (tree.nodes.empty()) return absl::InvalidArgumentError(where + " has no nodes");
      for (size_t k = 0; k < tree.nodes.size(); ++k) {
        const TreeNode& node = tree.nodes[k];
        if (node.feature < 0 || node.feature >= static_cast<int>(features.size()))
          return absl::InvalidArgumentError(
              absl::StrCat(where, " node ", k, ": feature index ", node.feature, " out of range"));
        for (int child : {node.left, node.right}) {
          // Children must point forward (no cycles) or to an existing leaf.
          if (child > 0 &&
              (child <= static_cast<int>(k) || child >= static_cast<int>(tree.nodes.size())))
            return absl::InvalidArgumentError(
                absl::StrCat(where, " node ", k, ": child node ", child, " out of range"));
          if (child <= 0 && -child >= static_cast<int>(tree.leaves.size()))
            return absl::InvalidArgumentError(
                absl::StrCat(where, " node ", k, ": leaf ", -child, " out of range"));
        }
      }
    }
  }
  return absl::OkStatus();
}

int Cascade::Run(const IntegralImages& ii, int ox, int oy) const {
  bool contrast = false;
  const float norm = VarianceNormFactor(ii, ox, oy, width, height, &contrast);
  if (!contrast) return -1;
  for (size_t s = 0; s < stages.size(); ++s) {
    double sum = 0;
    for (const Tree& tree : stages[s].trees) sum += tree.Evaluate(ii, features, ox, oy, norm);
    if (sum < stages[s].threshold) return -static_cast<int>(s);
  }
  return 1;
}

bool Cascade::HasTilted() const {
  return std::any_of(features.begin(), features.end(),
                     [](const HaarFeature& f) { return f.tilted; });
}

int Cascade::Passes(const IntegralImages& ii, int ox, int oy) const {
  bool contrast = false;
  const float norm = VarianceNormFactor(ii, ox, oy, width, height, &contrast);
  if (!contrast) return 0;
  for (size_t s = 0; s < stages.size(); ++s) {
    double sum = 0;
    for (const Tree& tree : stages[s].trees) sum += tree.Evaluate(ii, features, ox, oy, norm);
    if (sum < stages[s].threshold) return static_cast<int>(s);
  }
  return static_cast<int>(stages.size());
}

absl::Status TrainOptions::Validate() const {
  const auto bad = [](const char* field, const char* what) {
    return absl::InvalidArgumentError(absl::StrCat("cascade training ", field, " ", what));
  };
  if (width < 6 || height < 6 || width > 64 || height > 64)
    return bad("width/height", "must be in [6, 64]");
  if (max_stages < 1 || max_stages > 100) return bad("max_stages", "must be in [1, 100]");
  if (!(min_hit_rate > 0.5 && min_hit_rate <= 1)) return bad("min_hit_rate", "must be in (0.5, 1]");
  if (!(max_false_alarm > 0 && max_false_alarm < 1))
    return bad("max_false_alarm", "must be in (0, 1)");
  if (max_trees_per_stage < 1 || max_trees_per_stage > 10000)
    return bad("max_trees_per_stage", "must be in [1, 10000]");
  if (splits < 1 || splits > 16) return bad("splits", "must be in [1, 16]");
  if (!(negatives_per_positive > 0 && negatives_per_positive <= 100))
    return bad("negatives_per_positive", "must be in (0, 100]");
  if (features_per_stage < 0) return bad("features_per_stage", "must be >= 0");
  if (!(target_false_alarm >= 0 && target_false_alarm < 1))
    return bad("target_false_alarm", "must be in [0, 1)");
  if (!(scale_factor > 1)) return bad("scale_factor", "must be > 1");
  if (threads < 1 || threads > 64) return bad("threads", "must be in [1, 64]");
  return absl::OkStatus();
}

BoostResult Boost(const std::vector<IntegralImages>& samples, const std::vector<int>& labels,
                  const std::vector<HaarFeature>& features, int rounds, int splits,
                  SplitCriterion criterion, int threads) {
  ValueTable table;
  table.Build(samples, Norms(samples), features, threads);
  BoostResult result;
  result.stage =
      GentleBoost(table, features, labels, rounds, splits, criterion, threads,
                  [&](const std::vector<double>& sums) {
                    size_t wrong = 0;
                    for (size_t i = 0; i < sums.size(); ++i)
                      wrong += (sums[i] >= 0 ? 1 : -1) != labels[i];
                    result.training_error.push_back(static_cast<double>(wrong) / sums.size());
                    return wrong == 0;
                  });
  return result;
}

absl::StatusOr<Cascade> TrainCascade(const std::vector<cv::Mat>& positives,
                                     const std::vector<NegativeImage>& negatives,
                                     const TrainOptions& o, const JobContext& job,
                                     TrainReport* report) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  if (positives.size() < 2)
    return absl::InvalidArgumentError("cascade training needs at least 2 positives");
  if (negatives.empty())
    return absl::InvalidArgumentError("cascade training needs negative images");
  std::vector<IntegralImages> pos;
  for (size_t i = 0; i < positives.size(); ++i) {
    const cv::Mat& p = positives[i];
    if (p.type() != CV_8UC1 || p.cols != o.width || p.rows != o.height)
      return absl::InvalidArgumentError(
          absl::StrCat("positive ", i, " is not a ", o.width, "x", o.height, " 8-bit grey patch"));
    bool contrast = false;
    const IntegralImages ii = IntegralImages::Of(p);
    VarianceNormFactor(ii, 0, 0, o.width, o.height, &contrast);
    if (contrast) pos.push_back(ii);  // The detector rejects the others anyway.
  }
  for (size_t i = 0; i < negatives.size(); ++i)
    if (negatives[i].image.type() != CV_8UC1 || negatives[i].image.empty())
      return absl::InvalidArgumentError(
          absl::StrCat("negative image ", i, " is not an 8-bit grey image"));
  if (pos.size() < 2)
    return absl::InvalidArgumentError("fewer than 2 positives have enough contrast");

  TrainReport local_report;
  TrainReport& rep = report ? *report : local_report;
  rep = {};
  rep.positives = static_cast<int>(pos.size());
  const auto start = Clock::now();
  const std::vector<HaarFeature> all = EnumerateFeatures(o.width, o.height, o.tilted);
  rep.features_total = static_cast<int>(all.size());
  std::mt19937_64 rng(o.seed);
  Cascade cascade;
  cascade.width = o.width;
  cascade.height = o.height;
  std::map<int, int> global_of;
  for (int s = 0; s < o.max_stages; ++s) {
    if (job.cancel.Cancelled()) return absl::CancelledError("cascade training cancelled");
    const auto stage_start = Clock::now();
    StageReport sr;
    // Positives still accepted by the cascade so far.
    std::vector<IntegralImages> samples;
    for (const auto& p : pos)
      if (cascade.stages.empty() || cascade.Detects(p, 0, 0)) samples.push_back(p);
    const size_t num_pos = samples.size();
    if (num_pos < 2) {
      rep.stop_reason = "fewer than 2 positives pass the cascade";
      break;
    }
    const size_t need = static_cast<size_t>(std::ceil(o.negatives_per_positive * pos.size()));
    double scanned = 0, passed = 0;
    std::vector<IntegralImages> negs =
        cascade.stages.empty() ? std::vector<IntegralImages>{}
                               : Bootstrap(cascade, negatives, need, o, rng, &scanned, &passed);
    if (cascade.stages.empty()) {
      Cascade empty = cascade;  // No stage: every window with contrast passes.
      Stage accept_all;
      Tree constant;
      constant.nodes.push_back({0, std::numeric_limits<float>::max(), 0, -1});
      constant.leaves = {1.f, 1.f};
      accept_all.trees.push_back(constant);
      accept_all.threshold = 0;
      empty.features = {all.front()};
      empty.stages.push_back(accept_all);
      negs = Bootstrap(empty, negatives, need, o, rng, &scanned, &passed);
    }
    sr.bootstrap_seconds = Since(stage_start);
    sr.cascade_false_alarm = scanned > 0 ? passed / scanned : 0;
    sr.negatives = static_cast<int>(negs.size());
    if (!cascade.stages.empty() && sr.cascade_false_alarm < o.target_false_alarm) {
      rep.stop_reason =
          absl::StrFormat("false-alarm rate %.2g below the target", sr.cascade_false_alarm);
      break;
    }
    if (negs.size() < std::max<size_t>(10, need / 10)) {
      rep.stop_reason = absl::StrCat("bootstrap found only ", negs.size(), " negatives in ",
                                     static_cast<int64_t>(scanned), " windows");
      break;
    }
    std::vector<int> y(num_pos, 1);
    y.resize(num_pos + negs.size(), -1);
    for (auto& n : negs) samples.push_back(std::move(n));

    // The stage's feature subset, values presorted once.
    std::vector<int> subset_global(all.size());
    std::iota(subset_global.begin(), subset_global.end(), 0);
    if (o.features_per_stage > 0 && static_cast<size_t>(o.features_per_stage) < all.size()) {
      std::shuffle(subset_global.begin(), subset_global.end(), rng);
      subset_global.resize(o.features_per_stage);
      std::sort(subset_global.begin(), subset_global.end());
    }
    std::vector<HaarFeature> subset;
    for (int g : subset_global) subset.push_back(all[g]);
    ValueTable table;
    table.Build(samples, Norms(samples), subset, o.threads);

    float threshold = 0;
    Stage stage =
        GentleBoost(table, subset, y, o.max_trees_per_stage, o.splits, o.criterion, o.threads,
                    [&](const std::vector<double>& sums) {
                      std::vector<double> p(sums.begin(), sums.begin() + num_pos);
                      std::sort(p.begin(), p.end(), std::greater<>());
                      const size_t keep = std::clamp<size_t>(
                          static_cast<size_t>(std::ceil(o.min_hit_rate * num_pos)), 1, num_pos);
                      threshold = static_cast<float>(p[keep - 1]) - 1e-4f;
                      size_t hits = 0, alarms = 0;
                      for (size_t i = 0; i < sums.size(); ++i) {
                        if (sums[i] < threshold) continue;
                        (i < num_pos ? hits : alarms)++;
                      }
                      sr.hit_rate = static_cast<double>(hits) / num_pos;
                      sr.false_alarm = static_cast<double>(alarms) / (sums.size() - num_pos);
                      return sr.false_alarm <= o.max_false_alarm || job.cancel.Cancelled();
                    });
    if (job.cancel.Cancelled()) return absl::CancelledError("cascade training cancelled");
    stage.threshold = threshold;
    sr.trees = static_cast<int>(stage.trees.size());
    AdoptStage(std::move(stage), subset, &global_of, subset_global, &cascade);
    sr.seconds = Since(stage_start);
    rep.stages.push_back(sr);
    job.Report("train", static_cast<double>(s + 1) / o.max_stages,
               absl::StrFormat("stage %d: %d trees, hit %.3f, false alarm %.3f, %d negatives "
                               "(cascade false alarm %.2g), %.1f s (bootstrap %.1f s)",
                               s, sr.trees, sr.hit_rate, sr.false_alarm, sr.negatives,
                               sr.cascade_false_alarm, sr.seconds, sr.bootstrap_seconds));
  }
  if (rep.stop_reason.empty()) rep.stop_reason = "max_stages reached";
  rep.seconds = Since(start);
  if (cascade.stages.empty())
    return absl::FailedPreconditionError("cascade training produced no stage: " + rep.stop_reason);
  return cascade;
}

}  // namespace percept::localize
