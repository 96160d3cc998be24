#include <random>

#include <gtest/gtest.h>

#include "core/localize/haar.h"

namespace percept::localize {
namespace {

cv::Mat RandomImage(int w, int h, uint64_t seed) {
  cv::Mat m(h, w, CV_8U);
  std::mt19937_64 rng(seed);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>(rng() % 256);
  return m;
}

int64_t BruteUpright(const cv::Mat& m, int x, int y, int w, int h) {
  int64_t s = 0;
  for (int v = y; v < y + h; ++v)
    for (int u = x; u < x + w; ++u) s += m.at<uint8_t>(v, u);
  return s;
}

// The pixels of a 45-degree rectangle with top corner (x, y) (a pixel
// corner), w along the down-right and h along the down-left diagonal, in
// OpenCV's (Lienhart's) convention: with the pixel centre's offset (du, dv)
// from the corner and rotated coordinates a = du + dv, b = dv - du, the
// pixels with 0 <= a < 2w and 0 < b <= 2h.
int64_t BruteTilted(const cv::Mat& m, int x, int y, int w, int h) {
  int64_t s = 0;
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) {
      const double du = u + 0.5 - x, dv = v + 0.5 - y;
      const double a = du + dv, b = dv - du;
      if (a >= 0 && a < 2 * w && b > 0 && b <= 2 * h) s += m.at<uint8_t>(v, u);
    }
  return s;
}

TEST(LocalizeIntegralTest, UprightSumsEqualBruteForce) {
  const cv::Mat m = RandomImage(31, 23, 1);
  const IntegralImages ii = IntegralImages::Of(m);
  std::mt19937_64 rng(2);
  for (int k = 0; k < 500; ++k) {
    const int w = 1 + rng() % 30, h = 1 + rng() % 22;
    const int x = rng() % (32 - w), y = rng() % (24 - h);
    ASSERT_EQ(RectSum(ii, {x, y, w, h, 1}, 0, 0), BruteUpright(m, x, y, w, h))
        << x << " " << y << " " << w << " " << h;
  }
}

TEST(LocalizeIntegralTest, TiltedSumsEqualBruteForce) {
  const cv::Mat m = RandomImage(30, 30, 3);
  const IntegralImages ii = IntegralImages::Of(m);
  std::mt19937_64 rng(4);
  int tested = 0;
  while (tested < 500) {
    const int w = 1 + rng() % 12, h = 1 + rng() % 12, x = rng() % 31, y = rng() % 31;
    if (x - h < 0 || x + w > 30 || y + w + h > 30) continue;
    ASSERT_EQ(TiltedRectSum(ii, {x, y, w, h, 1}, 0, 0), BruteTilted(m, x, y, w, h))
        << x << " " << y << " " << w << " " << h;
    ++tested;
  }
}

TEST(LocalizeIntegralTest, TiltedRectOfSizeOneIsTwoPixels) {
  // w = h = 1 at corner (3, 2) covers pixels (2, 2) and (2, 3), the column
  // left of the corner.
  cv::Mat m(6, 6, CV_8U, cv::Scalar(0));
  m.at<uint8_t>(2, 2) = 10;
  m.at<uint8_t>(3, 2) = 100;
  m.at<uint8_t>(2, 3) = 1;
  const IntegralImages ii = IntegralImages::Of(m);
  EXPECT_EQ(TiltedRectSum(ii, {3, 2, 1, 1, 1}, 0, 0), 110);
}

TEST(LocalizeHaarFeatureTest, ValueEqualsWeightedRectangleSums) {
  const cv::Mat m = RandomImage(40, 40, 5);
  const IntegralImages ii = IntegralImages::Of(m);
  const std::vector<HaarFeature> features = EnumerateFeatures(12, 12, true);
  std::mt19937_64 rng(6);
  for (int k = 0; k < 300; ++k) {
    const HaarFeature& f = features[rng() % features.size()];
    const int ox = rng() % 28, oy = rng() % 28;
    double expected = 0;
    for (const HaarRect& r : f.rects) {
      if (r.weight == 0) continue;
      const int64_t s = f.tilted ? BruteTilted(m, ox + r.x, oy + r.y, r.w, r.h)
                                 : BruteUpright(m, ox + r.x, oy + r.y, r.w, r.h);
      expected += r.weight * s;
    }
    ASSERT_NEAR(RawFeatureValue(ii, f, ox, oy), expected, 1e-3 * std::abs(expected) + 1e-3);
  }
}

TEST(LocalizeHaarFeatureTest, FeaturesAreZeroOnAFlatPatch) {
  const cv::Mat m(20, 20, CV_8U, cv::Scalar(77));
  const IntegralImages ii = IntegralImages::Of(m);
  for (const HaarFeature& f : EnumerateFeatures(8, 8, true))
    ASSERT_EQ(RawFeatureValue(ii, f, 3, 4), 0.f);
}

TEST(LocalizeHaarFeatureTest, EnumerationCoversEveryKindInsideTheWindow) {
  const std::vector<HaarFeature> upright = EnumerateFeatures(20, 20, false);
  const std::vector<HaarFeature> all = EnumerateFeatures(20, 20, true);
  EXPECT_GT(all.size(), upright.size());
  std::vector<int> kinds(FeatureKindNames().size(), 0);
  for (const HaarFeature& f : all) {
    ++kinds[f.kind];
    for (const HaarRect& r : f.rects) {
      if (r.weight == 0) continue;
      if (f.tilted) {
        ASSERT_GE(r.x - r.h, 0);
        ASSERT_LE(r.x + r.w, 20);
        ASSERT_LE(r.y + r.w + r.h, 20);
      } else {
        ASSERT_LE(r.x + r.w, 20);
        ASSERT_LE(r.y + r.h, 20);
      }
    }
  }
  for (size_t k = 0; k < kinds.size(); ++k) EXPECT_GT(kinds[k], 0) << FeatureKindNames()[k];
  // Edge-x features over a 20 x 20 window: x + 2dx <= 20 and y + dy <= 20.
  int edge_x = 0;
  for (int x = 0; x < 20; ++x)
    for (int dx = 1; x + 2 * dx <= 20; ++dx) edge_x += 210;  // sum over y of (20 - y) choices of dy
  EXPECT_EQ(kinds[0], edge_x);
}

TEST(LocalizeHaarFeatureTest, VarianceNormalisationRejectsLowContrast) {
  cv::Mat m(20, 20, CV_8U, cv::Scalar(100));
  for (int y = 0; y < 20; ++y) m.at<uint8_t>(y, y % 20) = 105;
  bool ok = true;
  VarianceNormFactor(IntegralImages::Of(m), 0, 0, 20, 20, &ok);
  EXPECT_FALSE(ok);
  const cv::Mat noisy = RandomImage(20, 20, 7);
  const float f = VarianceNormFactor(IntegralImages::Of(noisy), 0, 0, 20, 20, &ok);
  EXPECT_TRUE(ok);
  // 1 / (A sigma) with sigma of uniform 0..255 about 74.
  EXPECT_NEAR(1.0 / (f * 18 * 18), 74, 8);
}

}  // namespace
}  // namespace percept::localize
