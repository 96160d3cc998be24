#include "core/localize/detect.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <numeric>
#include <optional>
#include <thread>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "absl/strings/str_cat.h"

namespace percept::localize {

absl::Status DetectOptions::Validate() const {
  if (!(scale_factor > 1)) return absl::InvalidArgumentError("detect scale_factor must be > 1");
  if (min_neighbors < 0) return absl::InvalidArgumentError("detect min_neighbors must be >= 0");
  if (!(group_eps > 0)) return absl::InvalidArgumentError("detect group_eps must be > 0");
  if (threads < 1 || threads > 64)
    return absl::InvalidArgumentError("detect threads must be in [1, 64]");
  if (max_stages < 0) return absl::InvalidArgumentError("detect max_stages must be >= 0");
  return absl::OkStatus();
}

namespace {

// A cascade laid out for one integral image size (what
// cv::CascadeClassifier precomputes per scale): every rectangle's four
// corners as element offsets from the window's corner, so a feature costs
// a few loads; the arithmetic is Cascade::Run's (haar.cc), so the results
// are identical. The three integral images share one element stride.
class LaidOutCascade {
 public:
  LaidOutCascade(const Cascade& c, const IntegralImages& ii)
      : cascade_(c),
        stride_(static_cast<int>(ii.sum.step1())),
        sum_(ii.sum.ptr<int>()),
        tilted_(ii.tilted.ptr<int>()),
        sqsum_(ii.sqsum.ptr<double>()) {
    for (const HaarFeature& f : c.features) {
      Feature out;
      out.tilted = f.tilted;
      out.three = f.rects[2].weight != 0.0f;
      for (int k = 0; k < 3; ++k) {
        const HaarRect& r = f.rects[k];
        out.weight[k] = r.weight;
        if (f.tilted) {
          out.corner[k] = {At(r.x, r.y), At(r.x - r.h, r.y + r.h), At(r.x + r.w, r.y + r.w),
                           At(r.x + r.w - r.h, r.y + r.w + r.h)};
        } else {
          out.corner[k] = {At(r.x, r.y), At(r.x + r.w, r.y), At(r.x, r.y + r.h),
                           At(r.x + r.w, r.y + r.h)};
        }
      }
      features_.push_back(out);
    }
    const int w = c.width - 2, h = c.height - 2;
    inner_ = {At(1, 1), At(1 + w, 1), At(1, 1 + h), At(1 + w, 1 + h)};
    inner_area_ = static_cast<double>(w) * h;
  }

  // Cascade::Run at (ox, oy).
  int Run(int ox, int oy) const {
    const int base = oy * stride_ + ox;
    bool contrast = false;
    const float norm = Norm(base, &contrast);
    if (!contrast) return -1;
    for (size_t s = 0; s < cascade_.stages.size(); ++s) {
      const Stage& stage = cascade_.stages[s];
      double sum = 0;
      for (const Tree& tree : stage.trees) sum += Evaluate(tree, base, norm);
      if (sum < stage.threshold) return -static_cast<int>(s);
    }
    return 1;
  }
  bool Detects(int ox, int oy) const { return Run(ox, oy) == 1; }

 private:
  using Corners = std::array<int, 4>;
  struct Feature {
    std::array<Corners, 3> corner;
    std::array<float, 3> weight;
    bool tilted = false, three = false;
  };

  int At(int x, int y) const { return y * stride_ + x; }

  static int Sum(const int* p, const Corners& c) {
    // Modular like haar.cc's int64 sums cast to int.
    return static_cast<int>(static_cast<uint32_t>(p[c[0]]) - static_cast<uint32_t>(p[c[1]]) -
                            static_cast<uint32_t>(p[c[2]]) + static_cast<uint32_t>(p[c[3]]));
  }

  // VarianceNormFactor of haar.cc.
  float Norm(int base, bool* contrast_ok) const {
    const int valsum = Sum(sum_ + base, inner_);
    const double* q = sqsum_ + base;
    const double sq = q[inner_[0]] - q[inner_[1]] - q[inner_[2]] + q[inner_[3]];
    const unsigned valsqsum = static_cast<unsigned>(sq);
    double nf = inner_area_ * valsqsum - static_cast<double>(valsum) * valsum;
    if (nf > 0.) {
      nf = std::sqrt(nf);
      const float factor = static_cast<float>(1. / nf);
      *contrast_ok = inner_area_ * factor < 1e-1;
      return factor;
    }
    *contrast_ok = false;
    return 1.f;
  }

  // RawFeatureValue of haar.cc.
  float Value(const Feature& f, int base) const {
    const int* p = (f.tilted ? tilted_ : sum_) + base;
    float value = f.weight[0] * Sum(p, f.corner[0]) + f.weight[1] * Sum(p, f.corner[1]);
    if (f.three) value += f.weight[2] * Sum(p, f.corner[2]);
    return value;
  }

  // Tree::Evaluate of cascade.cc.
  float Evaluate(const Tree& tree, int base, float norm) const {
    int idx = 0;
    do {
      const TreeNode& node = tree.nodes[idx];
      const float value = Value(features_[node.feature], base) * norm;
      idx = value < node.threshold ? node.left : node.right;
    } while (idx > 0);
    return tree.leaves[-idx];
  }

  const Cascade& cascade_;
  int stride_;
  const int *sum_, *tilted_;
  const double* sqsum_;
  std::vector<Feature> features_;
  Corners inner_{};
  double inner_area_ = 0;
};

// The first max_stages stages of `c` (all when 0 or more than it has).
const Cascade& Truncated(const Cascade& c, int max_stages, Cascade* storage) {
  if (max_stages <= 0 || max_stages >= static_cast<int>(c.stages.size())) return c;
  storage->name = c.name;
  storage->width = c.width;
  storage->height = c.height;
  storage->features = c.features;
  storage->stages.assign(c.stages.begin(), c.stages.begin() + max_stages);
  return *storage;
}

// The positions (row-major) of a dense search at scale f (windows of
// `window` pixels, x <= last.x, y <= last.y) whose window is similar to
// one of `near` (cv::SimilarRects at group_eps).
std::vector<cv::Point> SimilarPositions(const std::vector<cv::Rect>& near, float f, cv::Size window,
                                        cv::Point last, double eps) {
  const cv::SimilarRects similar(eps);
  std::vector<uint8_t> marked(static_cast<size_t>(last.x + 1) * (last.y + 1), 0);
  for (const cv::Rect& r : near) {
    const double delta =
        eps * (std::min(r.width, window.width) + std::min(r.height, window.height)) * 0.5;
    if (std::abs(r.width - window.width) > 2 * delta + 1 ||
        std::abs(r.height - window.height) > 2 * delta + 1)
      continue;
    const int x0 = std::max(0, static_cast<int>(std::floor((r.x - delta) / f)) - 1);
    const int x1 = std::min(last.x, static_cast<int>(std::ceil((r.x + delta) / f)) + 1);
    const int y0 = std::max(0, static_cast<int>(std::floor((r.y - delta) / f)) - 1);
    const int y1 = std::min(last.y, static_cast<int>(std::ceil((r.y + delta) / f)) + 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        if (similar(cv::Rect(cvRound(x * f), cvRound(y * f), window.width, window.height), r))
          marked[static_cast<size_t>(y) * (last.x + 1) + x] = 1;
  }
  std::vector<cv::Point> out;
  for (int y = 0; y <= last.y; ++y)
    for (int x = 0; x <= last.x; ++x)
      if (marked[static_cast<size_t>(y) * (last.x + 1) + x]) out.emplace_back(x, y);
  return out;
}

// Whether a window spanning rows [top, top + height) of the image meets
// the rows of one of `boxes`, each widened by half its height.
bool MeetsRowsOf(const std::vector<cv::Rect>& boxes, int top, int height) {
  return std::any_of(boxes.begin(), boxes.end(), [&](const cv::Rect& b) {
    return top < b.y + b.height + b.height / 2 && top + height > b.y - b.height / 2;
  });
}

// DetectWindows; with `near` (dense search only), a window is tested only
// where it is similar to one of `near`; with `rows_of`, only the rows of
// windows that meet the rows of one of those boxes are searched (each row
// as in the whole search).
absl::StatusOr<std::vector<cv::Rect>> SearchPyramid(
    const Cascade& full_a, const cv::Mat& image_a, const Cascade* full_b, const cv::Mat* image_b,
    const DetectOptions& o, const std::vector<cv::Rect>* near,
    const std::vector<cv::Rect>* rows_of = nullptr) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  Cascade storage_a, storage_b;
  const Cascade& a = Truncated(full_a, o.max_stages, &storage_a);
  const Cascade* b = full_b ? &Truncated(*full_b, o.max_stages, &storage_b) : nullptr;
  if (absl::Status s = a.Validate(); !s.ok()) return s;
  if (image_a.empty() || image_a.type() != CV_8UC1)
    return absl::InvalidArgumentError("detect: the image must be a non-empty 8-bit grey image");
  if (b) {
    if (absl::Status s = b->Validate(); !s.ok()) return s;
    if (!image_b || image_b->size() != image_a.size() || image_b->type() != CV_8UC1)
      return absl::InvalidArgumentError(
          "detect: the joint cascade's images must have the same size and type");
    if (b->width != a.width || b->height != a.height)
      return absl::InvalidArgumentError(
          "detect: the joint cascades must have the same window size");
  }
  const cv::Size max_size = o.max_size.area() > 0 ? o.max_size : image_a.size();
  // Scales as cv::CascadeClassifier: a double factor rounded to float.
  std::vector<float> scales;
  for (double factor = 1;; factor *= o.scale_factor) {
    const float f = static_cast<float>(factor);
    const cv::Size window(cvRound(a.width * factor), cvRound(a.height * factor));
    if (window.width > max_size.width || window.height > max_size.height) break;
    const cv::Size scaled(cvRound(image_a.cols / f), cvRound(image_a.rows / f));
    if (scaled.width < a.width + 1 || scaled.height < a.height + 1) break;
    if (window.width < o.min_size.width || window.height < o.min_size.height) continue;
    scales.push_back(f);
  }
  std::vector<cv::Rect> found;
  std::mutex mutex;
  std::vector<std::thread> pool;
  // Scales are taken in turn, largest image first.
  std::atomic<size_t> next{0};
  const int threads = std::min<int>(o.threads, std::max<size_t>(1, scales.size()));
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      std::vector<cv::Rect> local;
      for (size_t k = next++; k < scales.size(); k = next++) {
        const float f = scales[k];
        const cv::Size size(cvRound(image_a.cols / f), cvRound(image_a.rows / f));
        cv::Mat sa, sb;
        if (size == image_a.size()) {
          sa = image_a;
          if (b) sb = *image_b;
        } else {
          cv::resize(image_a, sa, size, 0, 0, cv::INTER_LINEAR_EXACT);
          if (b) cv::resize(*image_b, sb, size, 0, 0, cv::INTER_LINEAR_EXACT);
        }
        const IntegralImages ia = IntegralImages::Of(sa);
        IntegralImages ib;
        if (b) ib = IntegralImages::Of(sb);
        const LaidOutCascade fa(a, ia);
        std::optional<LaidOutCascade> fb;
        if (b) fb.emplace(*b, ib);
        const int step = o.dense || f >= 2 ? 1 : 2;
        const cv::Size window(cvRound(a.width * f), cvRound(a.height * f));
        if (near) {
          const cv::Point last(size.width - a.width, size.height - a.height);
          for (const cv::Point& p : SimilarPositions(*near, f, window, last, o.group_eps)) {
            if (fa.Run(p.x, p.y) != 1 || (fb && !fb->Detects(p.x, p.y))) continue;
            local.emplace_back(cvRound(p.x * f), cvRound(p.y * f), window.width, window.height);
          }
          continue;
        }
        for (int y = 0; y + a.height < size.height + 1; y += step) {
          if (rows_of && !MeetsRowsOf(*rows_of, cvRound(y * f), window.height)) continue;
          for (int x = 0; x + a.width < size.width + 1; x += step) {
            const int result = fa.Run(x, y);
            if (result == 0 && !o.dense) x += step;  // Rejected by stage 0: OpenCV skips one.
            if (result != 1) continue;
            if (fb && !fb->Detects(x, y)) continue;
            local.emplace_back(cvRound(x * f), cvRound(y * f), window.width, window.height);
          }
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      found.insert(found.end(), local.begin(), local.end());
    });
  }
  for (auto& th : pool) th.join();
  std::sort(found.begin(), found.end(), [](const cv::Rect& p, const cv::Rect& q) {
    return std::tie(p.y, p.x, p.width) < std::tie(q.y, q.x, q.width);
  });
  return found;
}

}  // namespace

absl::StatusOr<std::vector<cv::Rect>> DetectWindows(const Cascade& a, const cv::Mat& image_a,
                                                    const Cascade* b, const cv::Mat* image_b,
                                                    const DetectOptions& o) {
  return SearchPyramid(a, image_a, b, image_b, o, nullptr);
}

namespace {

// The average of windows, each weighted by its area.
struct AreaMean {
  double weight = 0, x = 0, y = 0, w = 0, h = 0;
  int count = 0;
  void Add(const cv::Rect& r) {
    const double a = r.area();
    weight += a;
    x += a * r.x, y += a * r.y, w += a * r.width, h += a * r.height;
    ++count;
  }
  Detection Get() const {
    return {cv::Rect(cvRound(x / weight), cvRound(y / weight), cvRound(w / weight),
                     cvRound(h / weight)),
            count};
  }
};

// cv::groupRectangles' clustering and filtering with each window weighted
// by its area in the average (Grouping::kArea).
std::vector<Detection> GroupByArea(const std::vector<cv::Rect>& rects, const DetectOptions& o) {
  std::vector<int> labels;
  const int n = cv::partition(rects, labels, cv::SimilarRects(o.group_eps));
  std::vector<AreaMean> clusters(n);
  for (size_t i = 0; i < rects.size(); ++i) clusters[labels[i]].Add(rects[i]);
  std::vector<Detection> averaged;
  for (const AreaMean& c : clusters)
    if (c.weight > 0) averaged.push_back(c.Get());
  std::vector<Detection> out;
  for (size_t i = 0; i < averaged.size(); ++i) {
    const Detection& d1 = averaged[i];
    if (d1.neighbors <= o.min_neighbors) continue;
    bool inside = false;
    for (size_t j = 0; j < averaged.size() && !inside; ++j) {
      const Detection& d2 = averaged[j];
      if (j == i || d2.neighbors <= o.min_neighbors) continue;
      const cv::Rect &r1 = d1.box, &r2 = d2.box;
      const int dx = cv::saturate_cast<int>(r2.width * o.group_eps);
      const int dy = cv::saturate_cast<int>(r2.height * o.group_eps);
      inside = r1.x >= r2.x - dx && r1.y >= r2.y - dy && r1.x + r1.width <= r2.x + r2.width + dx &&
               r1.y + r1.height <= r2.y + r2.height + dy &&
               (d2.neighbors > std::max(3, d1.neighbors) || d1.neighbors < 3);
    }
    if (!inside) out.push_back(d1);
  }
  return out;
}

// Greedy modes: each window scores the area of the windows similar to it
// (directly, cv::SimilarRects); from the best scoring one down, a window
// not yet taken and its similar windows not yet taken become one detection
// (their area-weighted average).
std::vector<Detection> GroupByMode(const std::vector<cv::Rect>& rects, const DetectOptions& o) {
  const cv::SimilarRects similar(o.group_eps);
  const size_t n = rects.size();
  std::vector<std::vector<int>> near(n);
  std::vector<double> score(n, 0);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j)
      if (similar(rects[i], rects[j]))
        near[i].push_back(static_cast<int>(j)), score[i] += rects[j].area();
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score[a] > score[b]; });
  std::vector<bool> used(n, false);
  std::vector<Detection> out;
  for (int i : order) {
    if (used[i]) continue;
    AreaMean mean;
    for (int j : near[i]) {
      if (used[j]) continue;
      mean.Add(rects[j]);
      used[j] = true;
    }
    if (mean.count <= o.min_neighbors) continue;
    const Detection d = mean.Get();
    bool inside = false;
    for (const Detection& e : out) inside = inside || (e.box & d.box).area() > 0.5 * d.box.area();
    if (!inside) out.push_back(d);
  }
  return out;
}

}  // namespace

std::vector<Detection> GroupWindows(std::vector<cv::Rect> rects, const DetectOptions& o) {
  if (o.grouping == Grouping::kArea) return GroupByArea(rects, o);
  if (o.grouping == Grouping::kMode) return GroupByMode(rects, o);
  std::vector<Detection> out;
  if (o.min_neighbors == 0) {
    for (const auto& r : rects) out.push_back({r, 1});
    return out;
  }
  std::vector<int> weights;
  cv::groupRectangles(rects, weights, o.min_neighbors, o.group_eps);
  for (size_t i = 0; i < rects.size(); ++i) out.push_back({rects[i], weights[i]});
  return out;
}

absl::StatusOr<std::vector<Detection>> Detect(const Cascade& cascade, const cv::Mat& image,
                                              const DetectOptions& options) {
  auto windows = DetectWindows(cascade, image, nullptr, nullptr, options);
  if (!windows.ok()) return windows.status();
  return GroupWindows(std::move(*windows), options);
}

absl::StatusOr<std::vector<Detection>> DetectJoint(const Cascade& a, const cv::Mat& image_a,
                                                   const Cascade& b, const cv::Mat& image_b,
                                                   const DetectOptions& options) {
  if (image_b.size() != image_a.size())
    return absl::InvalidArgumentError("detect: the joint cascade's images must have the same size");
  if (options.joint_per_window && options.joint_similar) {
    auto first = DetectWindows(a, image_a, nullptr, nullptr, options);
    if (!first.ok()) return first.status();
    // A dense search tests every position, so b is needed only where a
    // window is similar to one of a's: the same windows at a fraction of
    // the work.
    auto second =
        SearchPyramid(b, image_b, nullptr, nullptr, options, options.dense ? &*first : nullptr);
    if (!second.ok()) return second.status();
    const cv::SimilarRects similar(options.group_eps);
    const auto paired = [&](const std::vector<cv::Rect>& mine, const std::vector<cv::Rect>& theirs,
                            std::vector<cv::Rect>* out) {
      for (const cv::Rect& r : mine)
        if (std::any_of(theirs.begin(), theirs.end(),
                        [&](const cv::Rect& t) { return similar(r, t); }))
          out->push_back(r);
    };
    std::vector<cv::Rect> windows;
    paired(*first, *second, &windows);
    paired(*second, *first, &windows);
    return GroupWindows(std::move(windows), options);
  }
  if (options.joint_per_window) {
    auto windows = DetectWindows(a, image_a, &b, &image_b, options);
    if (!windows.ok()) return windows.status();
    return GroupWindows(std::move(*windows), options);
  }
  auto first = Detect(a, image_a, options);
  if (!first.ok()) return first.status();
  // Nothing for the second cascade to confirm: its search is skipped (its
  // input is still checked as the search would).
  if (first->empty()) {
    if (absl::Status s = b.Validate(); !s.ok()) return s;
    if (image_b.empty() || image_b.type() != CV_8UC1)
      return absl::InvalidArgumentError("detect: the image must be a non-empty 8-bit grey image");
    return std::vector<Detection>{};
  }
  std::vector<cv::Rect> first_boxes;
  for (const Detection& d : *first) first_boxes.push_back(d.box);
  auto second_windows = SearchPyramid(b, image_b, nullptr, nullptr, options, nullptr,
                                      options.joint_rows_only ? &first_boxes : nullptr);
  if (!second_windows.ok()) return second_windows.status();
  const std::vector<Detection> second = GroupWindows(std::move(*second_windows), options);
  std::vector<Detection> out;
  for (const Detection& d : *first) {
    const Detection* best = nullptr;
    double best_overlap = options.joint_overlap;
    for (const Detection& e : second) {
      const double i = (d.box & e.box).area(), u = d.box.area() + e.box.area() - i;
      if (u > 0 && i / u >= best_overlap) best_overlap = i / u, best = &e;
    }
    if (!best) continue;
    const cv::Rect box((d.box.x + best->box.x) / 2, (d.box.y + best->box.y) / 2,
                       (d.box.width + best->box.width) / 2, (d.box.height + best->box.height) / 2);
    out.push_back({box, std::min(d.neighbors, best->neighbors)});
  }
  return out;
}

}  // namespace percept::localize
