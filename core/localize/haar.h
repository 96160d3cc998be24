// Haar-like features over integral images (cascade paper, section IV-B;
// Viola and Jones; Lienhart's 45-degree rotated set).
//
// Integral images are OpenCV's (cv::integral): sum S(x, y) of the pixels
// above and left of corner (x, y), squared sum, and the tilted sum T(x, y)
// of the pixels in the 45-degree triangle above corner (x, y). An upright
// rectangle (x, y, w, h) sums S(x,y) - S(x+w,y) - S(x,y+h) + S(x+w,y+h); a
// tilted one - top corner at (x, y), w pixels along the down-right diagonal,
// h along the down-left one - sums T(x,y) - T(x-h,y+h) - T(x+w,y+w) +
// T(x+w-h,y+w+h) (the paper's F_r, OpenCV's convention).
//
// A feature is two or three weighted rectangles, the first the whole
// support with weight -1 and the others the "black" parts with positive
// weights that make the total weight zero over a flat patch; its value in
// a window is the weighted sum times the window's variance normalisation
// 1 / (A sigma) with A and sigma the area and grey standard deviation of
// the window less a one-pixel border (what cv::CascadeClassifier does, so
// exported cascades evaluate identically).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace percept::localize {

struct HaarRect {
  int x = 0, y = 0, w = 0, h = 0;
  float weight = 0;
};

struct HaarFeature {
  std::array<HaarRect, 3> rects;  // rects[2].weight == 0 when there are two.
  bool tilted = false;
  int kind = 0;  // Index into FeatureKindNames() (information only).
};

// "edge_x", "edge_y", "line_x3", "line_x4", "line_y3", "line_y4",
// "diagonal", "centre_surround", and the same eight with a "tilted_" prefix
// except diagonal (7 tilted kinds): the paper's eleven basis shapes in
// their upright and rotated forms (15 kinds).
const std::vector<std::string>& FeatureKindNames();

// Every feature of every kind, position and size inside a width x height
// base window (upright rects inside [0,w]x[0,h]; tilted ones with all
// corners inside the window). `tilted` false: the upright kinds only.
std::vector<HaarFeature> EnumerateFeatures(int width, int height, bool tilted = true);

// The three integral images of an 8-bit image, CV_32S / CV_64F / CV_32S,
// (rows + 1) x (cols + 1) each.
struct IntegralImages {
  cv::Mat sum, sqsum, tilted;
  static IntegralImages Of(const cv::Mat& grey);  // CV_8UC1.
  int width() const { return sum.cols - 1; }
  int height() const { return sum.rows - 1; }
};

// Sums of one rectangle at window offset (ox, oy).
int64_t RectSum(const IntegralImages& ii, const HaarRect& r, int ox, int oy);
int64_t TiltedRectSum(const IntegralImages& ii, const HaarRect& r, int ox, int oy);

// The weighted rectangle sums of `f` at window offset (ox, oy), before
// normalisation (float arithmetic as cv::CascadeClassifier).
float RawFeatureValue(const IntegralImages& ii, const HaarFeature& f, int ox, int oy);

// 1 / (A sigma) of the window (ox, oy, width, height) less its one-pixel
// border; `contrast_ok` false when A / (A sigma) >= 0.1 (sigma <= 10 grey
// levels), the windows cv::CascadeClassifier rejects outright.
float VarianceNormFactor(const IntegralImages& ii, int ox, int oy, int width, int height,
                         bool* contrast_ok);

}  // namespace percept::localize
