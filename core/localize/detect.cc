#include "core/localize/detect.h"

#include <algorithm>
#include <mutex>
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
  return absl::OkStatus();
}

absl::StatusOr<std::vector<cv::Rect>> DetectWindows(const Cascade& a, const cv::Mat& image_a,
                                                    const Cascade* b, const cv::Mat* image_b,
                                                    const DetectOptions& o) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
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
  const int threads = std::min<int>(o.threads, std::max<size_t>(1, scales.size()));
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      std::vector<cv::Rect> local;
      for (size_t k = t; k < scales.size(); k += threads) {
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
        const int step = f >= 2 ? 1 : 2;
        const cv::Size window(cvRound(a.width * f), cvRound(a.height * f));
        for (int y = 0; y + a.height < size.height + 1; y += step)
          for (int x = 0; x + a.width < size.width + 1; x += step) {
            const int result = a.Run(ia, x, y);
            if (result == 0) x += step;  // Rejected by stage 0: OpenCV skips a position.
            if (result != 1) continue;
            if (b && !b->Detects(ib, x, y)) continue;
            local.emplace_back(cvRound(x * f), cvRound(y * f), window.width, window.height);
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

namespace {

std::vector<Detection> Group(std::vector<cv::Rect> rects, const DetectOptions& o) {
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

}  // namespace

absl::StatusOr<std::vector<Detection>> Detect(const Cascade& cascade, const cv::Mat& image,
                                              const DetectOptions& options) {
  auto windows = DetectWindows(cascade, image, nullptr, nullptr, options);
  if (!windows.ok()) return windows.status();
  return Group(std::move(*windows), options);
}

absl::StatusOr<std::vector<Detection>> DetectJoint(const Cascade& a, const cv::Mat& image_a,
                                                   const Cascade& b, const cv::Mat& image_b,
                                                   const DetectOptions& options) {
  if (options.joint_per_window) {
    auto windows = DetectWindows(a, image_a, &b, &image_b, options);
    if (!windows.ok()) return windows.status();
    return Group(std::move(*windows), options);
  }
  if (image_b.size() != image_a.size())
    return absl::InvalidArgumentError("detect: the joint cascade's images must have the same size");
  auto first = Detect(a, image_a, options);
  if (!first.ok()) return first.status();
  auto second = Detect(b, image_b, options);
  if (!second.ok()) return second.status();
  std::vector<Detection> out;
  for (const Detection& d : *first) {
    const Detection* best = nullptr;
    double best_overlap = options.joint_overlap;
    for (const Detection& e : *second) {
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
