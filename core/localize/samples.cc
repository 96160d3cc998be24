#include "core/localize/samples.h"

#include <algorithm>
#include <map>

#include <opencv2/imgproc.hpp>

namespace percept::localize {

std::vector<ObjectClass> DefaultClasses() {
  return {{10, "chair", 16, 24},
          {11, "kurt", 20, 20},
          {12, "volksbot", 20, 20},
          {13, "person", 12, 30}};
}

cv::Rect AspectBox(const cv::Rect& r, int width, int height) {
  double w = r.width, h = r.height;
  if (w * height < h * width) {
    w = h * width / height;
  } else {
    h = w * height / width;
  }
  const double cx = r.x + r.width / 2.0, cy = r.y + r.height / 2.0;
  return {cvRound(cx - w / 2), cvRound(cy - h / 2), cvRound(w), cvRound(h)};
}

cv::Mat Patch(const cv::Mat& image, const cv::Rect& box, int width, int height) {
  cv::Mat padded;
  const int pad = std::max(
      {0, -box.x, -box.y, box.x + box.width - image.cols, box.y + box.height - image.rows});
  cv::copyMakeBorder(image, padded, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(0));
  const cv::Mat crop = padded(cv::Rect(box.x + pad, box.y + pad, box.width, box.height));
  cv::Mat out;
  cv::resize(crop, out, cv::Size(width, height), 0, 0,
             box.width > width ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

double Overlap(const cv::Rect& a, const cv::Rect& b) {
  const double i = (a & b).area();
  const double u = a.area() + b.area() - i;
  return u > 0 ? i / u : 0;
}

std::vector<TruthBox> TruthBoxes(const RenderedView& view, const std::vector<int32_t>& labels,
                                 const std::vector<int32_t>& instances,
                                 const std::vector<ObjectClass>& classes,
                                 const std::vector<ObjectBox>& boxes) {
  struct Extent {
    int32_t label = 0;
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1, pixels = 0;
  };
  std::map<int32_t, Extent> extents;
  for (int y = 0; y < view.point.rows; ++y)
    for (int x = 0; x < view.point.cols; ++x) {
      const int i = view.point.at<int>(y, x);
      if (i < 0 || static_cast<size_t>(i) >= instances.size() || instances[i] == 0) continue;
      Extent& e = extents[instances[i]];
      e.label = labels[i];
      e.x0 = std::min(e.x0, x), e.y0 = std::min(e.y0, y);
      e.x1 = std::max(e.x1, x), e.y1 = std::max(e.y1, y);
      ++e.pixels;
    }
  std::vector<TruthBox> out;
  const cv::Rect image(0, 0, view.camera.width, view.camera.height);
  for (const auto& [instance, e] : extents) {
    int c = -1;
    for (size_t k = 0; k < classes.size(); ++k)
      if (classes[k].label == e.label) c = static_cast<int>(k);
    if (c < 0) continue;
    TruthBox t;
    t.instance = instance;
    t.label = e.label;
    t.class_index = c;
    t.pixels = e.pixels;
    const cv::Rect tight(e.x0, e.y0, e.x1 - e.x0 + 1, e.y1 - e.y0 + 1);
    t.box = AspectBox(tight, classes[c].width, classes[c].height);
    const cv::Rect inner(1, 1, image.width - 2, image.height - 2);
    t.valid = (t.box & inner) == t.box && t.box.width >= classes[c].width &&
              t.box.height >= classes[c].height;
    for (const ObjectBox& b : boxes) {
      if (b.instance != instance || !t.valid) continue;
      double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
      bool behind = false;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner =
            b.center + 0.5 * Eigen::Vector3d((k & 1 ? 1 : -1) * b.size.x(),
                                             (k & 2 ? 1 : -1) * b.size.y(),
                                             (k & 4 ? 1 : -1) * b.size.z());
        Eigen::Vector2d px;
        if (!view.Project(b.pose * corner, &px, nullptr)) {
          behind = true;
          continue;
        }
        u0 = std::min(u0, px.x()), v0 = std::min(v0, px.y());
        u1 = std::max(u1, px.x()), v1 = std::max(v1, px.y());
      }
      const bool inside = !behind && u0 >= 0 && v0 >= 0 && u1 < image.width && v1 < image.height;
      t.valid = inside && tight.height >= 0.6 * (v1 - v0) && tight.width >= 0.4 * (u1 - u0);
    }
    out.push_back(t);
  }
  return out;
}

}  // namespace percept::localize
