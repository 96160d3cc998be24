#include "core/localize/haar.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace percept::localize {
namespace {

enum Kind {
  kEdgeX,
  kEdgeY,
  kLineX3,
  kLineX4,
  kLineY3,
  kLineY4,
  kDiagonal,
  kCentreSurround,
  kTiltedEdgeX,
  kTiltedEdgeY,
  kTiltedLineX3,
  kTiltedLineX4,
  kTiltedLineY3,
  kTiltedLineY4,
  kTiltedCentreSurround,
  kKinds
};

HaarFeature Make(int kind, bool tilted, HaarRect a, HaarRect b, HaarRect c = {}) {
  HaarFeature f;
  f.rects = {a, b, c};
  f.tilted = tilted;
  f.kind = kind;
  return f;
}

bool UprightFits(int x, int y, int w, int h, int W, int H) { return x + w <= W && y + h <= H; }

// A tilted rect's corners: (x, y), (x + w, y + w), (x - h, y + h), (x + w - h, y + w + h).
bool TiltedFits(int x, int y, int w, int h, int W, int H) {
  return x - h >= 0 && x + w <= W && y + w + h <= H;
}

void AddUpright(int x, int y, int dx, int dy, int W, int H, std::vector<HaarFeature>* out) {
  if (UprightFits(x, y, 2 * dx, dy, W, H))
    out->push_back(Make(kEdgeX, false, {x, y, 2 * dx, dy, -1}, {x + dx, y, dx, dy, 2}));
  if (UprightFits(x, y, dx, 2 * dy, W, H))
    out->push_back(Make(kEdgeY, false, {x, y, dx, 2 * dy, -1}, {x, y + dy, dx, dy, 2}));
  if (UprightFits(x, y, 3 * dx, dy, W, H))
    out->push_back(Make(kLineX3, false, {x, y, 3 * dx, dy, -1}, {x + dx, y, dx, dy, 3}));
  if (UprightFits(x, y, 4 * dx, dy, W, H))
    out->push_back(Make(kLineX4, false, {x, y, 4 * dx, dy, -1}, {x + dx, y, 2 * dx, dy, 2}));
  if (UprightFits(x, y, dx, 3 * dy, W, H))
    out->push_back(Make(kLineY3, false, {x, y, dx, 3 * dy, -1}, {x, y + dy, dx, dy, 3}));
  if (UprightFits(x, y, dx, 4 * dy, W, H))
    out->push_back(Make(kLineY4, false, {x, y, dx, 4 * dy, -1}, {x, y + dy, dx, 2 * dy, 2}));
  if (UprightFits(x, y, 2 * dx, 2 * dy, W, H))
    out->push_back(Make(kDiagonal, false, {x, y, 2 * dx, 2 * dy, -1}, {x, y, dx, dy, 2},
                        {x + dx, y + dy, dx, dy, 2}));
  if (UprightFits(x, y, 3 * dx, 3 * dy, W, H))
    out->push_back(
        Make(kCentreSurround, false, {x, y, 3 * dx, 3 * dy, -1}, {x + dx, y + dy, dx, dy, 9}));
}

// Sub-rect offsets along the w (down-right) and h (down-left) directions:
// a steps along w and b along h move the top corner by (a - b, a + b).
void AddTilted(int x, int y, int dx, int dy, int W, int H, std::vector<HaarFeature>* out) {
  if (TiltedFits(x, y, 2 * dx, dy, W, H))
    out->push_back(Make(kTiltedEdgeX, true, {x, y, 2 * dx, dy, -1}, {x, y, dx, dy, 2}));
  if (TiltedFits(x, y, dx, 2 * dy, W, H))
    out->push_back(Make(kTiltedEdgeY, true, {x, y, dx, 2 * dy, -1}, {x, y, dx, dy, 2}));
  if (TiltedFits(x, y, 3 * dx, dy, W, H))
    out->push_back(Make(kTiltedLineX3, true, {x, y, 3 * dx, dy, -1}, {x + dx, y + dx, dx, dy, 3}));
  if (TiltedFits(x, y, 4 * dx, dy, W, H))
    out->push_back(
        Make(kTiltedLineX4, true, {x, y, 4 * dx, dy, -1}, {x + dx, y + dx, 2 * dx, dy, 2}));
  if (TiltedFits(x, y, dx, 3 * dy, W, H))
    out->push_back(Make(kTiltedLineY3, true, {x, y, dx, 3 * dy, -1}, {x - dy, y + dy, dx, dy, 3}));
  if (TiltedFits(x, y, dx, 4 * dy, W, H))
    out->push_back(
        Make(kTiltedLineY4, true, {x, y, dx, 4 * dy, -1}, {x - dy, y + dy, dx, 2 * dy, 2}));
  if (TiltedFits(x, y, 3 * dx, 3 * dy, W, H))
    out->push_back(Make(kTiltedCentreSurround, true, {x, y, 3 * dx, 3 * dy, -1},
                        {x + dx - dy, y + dx + dy, dx, dy, 9}));
}

}  // namespace

const std::vector<std::string>& FeatureKindNames() {
  static const std::vector<std::string> names = {
      "edge_x",         "edge_y",          "line_x3",
      "line_x4",        "line_y3",         "line_y4",
      "diagonal",       "centre_surround", "tilted_edge_x",
      "tilted_edge_y",  "tilted_line_x3",  "tilted_line_x4",
      "tilted_line_y3", "tilted_line_y4",  "tilted_centre_surround"};
  return names;
}

std::vector<HaarFeature> EnumerateFeatures(int width, int height, bool tilted) {
  std::vector<HaarFeature> out;
  for (int x = 0; x < width; ++x)
    for (int y = 0; y < height; ++y)
      for (int dx = 1; dx <= width; ++dx)
        for (int dy = 1; dy <= height; ++dy) {
          AddUpright(x, y, dx, dy, width, height, &out);
          if (tilted) AddTilted(x, y, dx, dy, width, height, &out);
        }
  return out;
}

IntegralImages IntegralImages::Of(const cv::Mat& grey) {
  IntegralImages ii;
  cv::integral(grey, ii.sum, ii.sqsum, ii.tilted, CV_32S, CV_64F);
  return ii;
}

int64_t RectSum(const IntegralImages& ii, const HaarRect& r, int ox, int oy) {
  const int x = ox + r.x, y = oy + r.y;
  return static_cast<int64_t>(ii.sum.at<int>(y, x)) - ii.sum.at<int>(y, x + r.w) -
         ii.sum.at<int>(y + r.h, x) + ii.sum.at<int>(y + r.h, x + r.w);
}

int64_t TiltedRectSum(const IntegralImages& ii, const HaarRect& r, int ox, int oy) {
  const int x = ox + r.x, y = oy + r.y;
  const cv::Mat& t = ii.tilted;
  return static_cast<int64_t>(t.at<int>(y, x)) - t.at<int>(y + r.h, x - r.h) -
         t.at<int>(y + r.w, x + r.w) + t.at<int>(y + r.w + r.h, x + r.w - r.h);
}

float RawFeatureValue(const IntegralImages& ii, const HaarFeature& f, int ox, int oy) {
  const auto sum = [&](const HaarRect& r) {
    return static_cast<int>(f.tilted ? TiltedRectSum(ii, r, ox, oy) : RectSum(ii, r, ox, oy));
  };
  float value = f.rects[0].weight * sum(f.rects[0]) + f.rects[1].weight * sum(f.rects[1]);
  if (f.rects[2].weight != 0.0f) value += f.rects[2].weight * sum(f.rects[2]);
  return value;
}

float VarianceNormFactor(const IntegralImages& ii, int ox, int oy, int width, int height,
                         bool* contrast_ok) {
  const HaarRect inner{1, 1, width - 2, height - 2, 1};
  const int x = ox + 1, y = oy + 1, w = width - 2, h = height - 2;
  const int valsum = static_cast<int>(RectSum(ii, inner, ox, oy));
  const double sq = ii.sqsum.at<double>(y, x) - ii.sqsum.at<double>(y, x + w) -
                    ii.sqsum.at<double>(y + h, x) + ii.sqsum.at<double>(y + h, x + w);
  const unsigned valsqsum = static_cast<unsigned>(sq);
  const double area = static_cast<double>(w) * h;
  double nf = area * valsqsum - static_cast<double>(valsum) * valsum;
  if (nf > 0.) {
    nf = std::sqrt(nf);
    const float factor = static_cast<float>(1. / nf);
    if (contrast_ok) *contrast_ok = area * factor < 1e-1;
    return factor;
  }
  if (contrast_ok) *contrast_ok = false;
  return 1.f;
}

}  // namespace percept::localize
