// Detection rules (detect.h): window grouping (OpenCV's and the
// area-weighted average), the joint cascade per window and serially, and
// the stages used for classification.
#include <algorithm>
#include <random>
#include <set>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "core/localize/detect.h"
#include "core/localize/params.h"

namespace percept::localize {
namespace {

using Key = std::tuple<int, int, int, int, int>;  // x y w h neighbours.

std::set<Key> Keys(const std::vector<Detection>& found) {
  std::set<Key> out;
  for (const Detection& d : found)
    out.insert({d.box.x, d.box.y, d.box.width, d.box.height, d.neighbors});
  return out;
}

// A chain of windows over three scales: three 20 x 20 at (10, 10), one
// 24 x 24 at (8, 8), one 28 x 28 at (6, 6). Neighbouring sizes are similar
// at eps 0.2 (corners within 4 and 4.8 pixels), 20 and 28 are not, so
// cv::partition joins all five into one cluster.
std::vector<cv::Rect> ChainOfScales() {
  return {{10, 10, 20, 20}, {10, 10, 20, 20}, {10, 10, 20, 20}, {8, 8, 24, 24}, {6, 6, 28, 28}};
}

TEST(LocalizeGroupingTest, OpenCvGroupingAveragesWindowsEqually) {
  DetectOptions o;
  o.min_neighbors = 1;
  // x = (3 * 10 + 8 + 6) / 5 = 8.8, w = (3 * 20 + 24 + 28) / 5 = 22.4.
  EXPECT_EQ(Keys(GroupWindows(ChainOfScales(), o)), (std::set<Key>{{9, 9, 22, 22, 5}}));
  std::vector<cv::Rect> theirs = ChainOfScales();
  std::vector<int> weights;
  cv::groupRectangles(theirs, weights, 1, 0.2);
  ASSERT_EQ(theirs.size(), 1u);
  EXPECT_EQ(theirs[0], cv::Rect(9, 9, 22, 22));
}

TEST(LocalizeGroupingTest, AreaGroupingWeighsEachWindowByItsArea) {
  DetectOptions o;
  o.min_neighbors = 1;
  o.grouping = Grouping::kArea;
  // Weights 400 (x3), 576, 784, total 2560:
  // x = (1200 * 10 + 576 * 8 + 784 * 6) / 2560 = 8.325,
  // w = (1200 * 20 + 576 * 24 + 784 * 28) / 2560 = 23.35.
  EXPECT_EQ(Keys(GroupWindows(ChainOfScales(), o)), (std::set<Key>{{8, 8, 23, 23, 5}}));
}

// A chain: 4 windows 40 x 40 at (0, 0) ~ one 34 x 34 at (3, 3) ~ one 28 x 28
// at (6, 6) ~ 6 windows 24 x 24 at (8, 8); each similar (eps 0.2) to its
// neighbours in the chain only.
TEST(LocalizeGroupingTest, ModeGroupingTakesTheBestScoringWindowsNeighboursOnly) {
  std::vector<cv::Rect> chain(4, cv::Rect(0, 0, 40, 40));
  chain.push_back({3, 3, 34, 34});
  chain.push_back({6, 6, 28, 28});
  for (int k = 0; k < 6; ++k) chain.push_back({8, 8, 24, 24});
  DetectOptions o;
  o.min_neighbors = 1;
  o.grouping = Grouping::kArea;
  // One transitive cluster of all 12, averaged by area.
  EXPECT_EQ(Keys(GroupWindows(chain, o)), (std::set<Key>{{3, 3, 34, 34, 12}}));
  // The 34 x 34 scores most (the 40s, itself and the 28): those six; the
  // 24s then lie inside that detection.
  o.grouping = Grouping::kMode;
  EXPECT_EQ(Keys(GroupWindows(chain, o)), (std::set<Key>{{1, 1, 38, 38, 6}}));
  // Two groups apart: both, unless too few windows.
  std::vector<cv::Rect> apart(3, cv::Rect(0, 0, 40, 40));
  for (int k = 0; k < 5; ++k) apart.push_back({100, 100, 12, 12});
  EXPECT_EQ(Keys(GroupWindows(apart, o)),
            (std::set<Key>{{0, 0, 40, 40, 3}, {100, 100, 12, 12, 5}}));
  o.min_neighbors = 3;
  EXPECT_EQ(Keys(GroupWindows(apart, o)), (std::set<Key>{{100, 100, 12, 12, 5}}));
}

TEST(LocalizeGroupingTest, MinNeighborsDropsSmallClusters) {
  for (Grouping g : {Grouping::kOpenCv, Grouping::kArea}) {
    DetectOptions o;
    o.grouping = g;
    o.min_neighbors = 4;
    EXPECT_EQ(GroupWindows(ChainOfScales(), o).size(), 1u);
    o.min_neighbors = 5;  // The cluster must have more than min_neighbors windows.
    EXPECT_TRUE(GroupWindows(ChainOfScales(), o).empty());
  }
  // min_neighbors 0: OpenCV's keeps the raw windows, kArea groups them and
  // keeps clusters of one window.
  std::vector<cv::Rect> windows = ChainOfScales();
  windows.push_back({100, 100, 20, 20});
  DetectOptions o;
  o.min_neighbors = 0;
  EXPECT_EQ(GroupWindows(windows, o).size(), 6u);
  o.grouping = Grouping::kArea;
  EXPECT_EQ(Keys(GroupWindows(windows, o)),
            (std::set<Key>{{8, 8, 23, 23, 5}, {100, 100, 20, 20, 1}}));
}

TEST(LocalizeGroupingTest, AreaGroupingEqualsOpenCvOnClustersOfOneSize) {
  // Equal sizes: equal weights, so the same averages and the same rule for
  // clusters inside others (here two small clusters inside a large one:
  // one with 2 windows is dropped, one with 4 windows is not, because the
  // large cluster's 4 windows are not more than max(3, 4)).
  std::vector<cv::Rect> windows;
  for (int k = 0; k < 4; ++k) windows.push_back({40 + k, 40, 60, 60});
  windows.push_back({50, 50, 12, 12});
  windows.push_back({51, 52, 12, 12});
  for (int k = 0; k < 4; ++k) windows.push_back({70, 70 + k, 12, 12});
  windows.push_back({200, 10, 30, 30});
  windows.push_back({202, 12, 30, 30});
  for (int min_neighbors : {1, 2}) {
    DetectOptions o;
    o.min_neighbors = min_neighbors;
    const std::set<Key> opencv = Keys(GroupWindows(windows, o));
    o.grouping = Grouping::kArea;
    EXPECT_EQ(Keys(GroupWindows(windows, o)), opencv) << min_neighbors;
  }
  DetectOptions o;
  o.min_neighbors = 1;
  o.grouping = Grouping::kArea;
  // (40+41+42+43)/4 = 41.5 rounds to even (cvRound): 42.
  EXPECT_EQ(Keys(GroupWindows(windows, o)),
            (std::set<Key>{{42, 40, 60, 60, 4}, {70, 72, 12, 12, 4}, {201, 11, 30, 30, 2}}));
}

// A one-stage cascade of one stump on a centre-surround feature of a
// 12 x 12 window: accepts windows whose centre is brighter than their
// surround by more than `threshold` (variance-normalised value).
Cascade CentreCascade(float threshold) {
  Cascade c;
  c.name = "centre";
  c.width = c.height = 12;
  HaarFeature f;
  f.rects[0] = {0, 0, 12, 12, -1.f};
  f.rects[1] = {4, 4, 4, 4, 9.f};
  c.features.push_back(f);
  Stage s;
  Tree t;
  t.nodes.push_back({0, threshold, 0, -1});  // value < threshold: leaf 0 (-1), else leaf 1 (+1).
  t.leaves = {-1.f, 1.f};
  s.trees.push_back(t);
  s.threshold = 0;
  c.stages.push_back(s);
  return c;
}

// Noise with bright 6 x 6 blobs at the given corners.
cv::Mat Blobs(uint32_t seed, const std::vector<cv::Point>& at) {
  std::mt19937 rng(seed);
  cv::Mat image(60, 90, CV_8UC1);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) image.at<uint8_t>(y, x) = 40 + rng() % 40;
  for (const cv::Point& p : at) image(cv::Rect(p.x, p.y, 6, 6)).setTo(230);
  return image;
}

std::set<std::pair<int, int>> Corners(const std::vector<cv::Rect>& windows) {
  std::set<std::pair<int, int>> out;
  for (const cv::Rect& r : windows) out.insert({r.x, r.y});
  return out;
}

TEST(LocalizeJointCascadeTest, PerWindowAcceptsExactlyTheWindowsBothCascadesAccept) {
  const Cascade a = CentreCascade(1.0f), b = CentreCascade(1.0f);
  const cv::Mat image_a = Blobs(1, {{20, 20}, {60, 30}});
  const cv::Mat image_b = Blobs(2, {{22, 21}, {40, 10}});
  DetectOptions o;
  o.max_size = {12, 12};  // Scale 1 only, so windows are image pixels.
  auto alone_a = DetectWindows(a, image_a, nullptr, nullptr, o);
  auto alone_b = DetectWindows(b, image_b, nullptr, nullptr, o);
  auto joint = DetectWindows(a, image_a, &b, &image_b, o);
  ASSERT_TRUE(alone_a.ok() && alone_b.ok() && joint.ok());
  // The windows of `a` that `b` accepts in its own image.
  const IntegralImages ii_b = IntegralImages::Of(image_b);
  std::vector<cv::Rect> expected;
  for (const cv::Rect& r : *alone_a)
    if (b.Detects(ii_b, r.x, r.y)) expected.push_back(r);
  EXPECT_EQ(Corners(*joint), Corners(expected));
  EXPECT_FALSE(joint->empty());
  EXPECT_LT(joint->size(), alone_a->size());
  EXPECT_LT(joint->size(), alone_b->size());
  // Only around the blob both images show (a's at 20,20, b's at 22,21).
  for (const cv::Rect& r : *joint) {
    EXPECT_GE(r.x, 20 + 6 - 12);
    EXPECT_LE(r.x, 22);
    EXPECT_GE(r.y, 21 + 6 - 12);
    EXPECT_LE(r.y, 20);
  }
  // DetectJoint per window = those windows grouped.
  o.joint_per_window = true;
  o.min_neighbors = 1;
  for (Grouping g : {Grouping::kOpenCv, Grouping::kArea}) {
    o.grouping = g;
    auto grouped = DetectJoint(a, image_a, b, image_b, o);
    ASSERT_TRUE(grouped.ok());
    EXPECT_EQ(Keys(*grouped), Keys(GroupWindows(*joint, o)));
    EXPECT_EQ(grouped->size(), 1u);
  }
}

TEST(LocalizeJointCascadeTest, SimilarWindowsPairAcrossTheTwoCascades) {
  const Cascade a = CentreCascade(1.0f), b = CentreCascade(1.0f);
  // b's blob 3 pixels right of a's: no window is accepted by both, but
  // windows 2 or 4 pixels apart are similar (corners within 0.2 x 12).
  const cv::Mat image_a = Blobs(1, {{20, 20}, {60, 30}});
  const cv::Mat image_b = Blobs(2, {{23, 20}, {40, 10}});
  DetectOptions o;
  o.max_size = {12, 12};
  o.min_neighbors = 0;
  o.grouping = Grouping::kArea;
  o.joint_per_window = true;
  auto exact = DetectJoint(a, image_a, b, image_b, o);
  o.joint_similar = true;
  auto similar = DetectJoint(a, image_a, b, image_b, o);
  auto alone_a = DetectWindows(a, image_a, nullptr, nullptr, o);
  auto alone_b = DetectWindows(b, image_b, nullptr, nullptr, o);
  ASSERT_TRUE(exact.ok() && similar.ok() && alone_a.ok() && alone_b.ok());
  // Expected: the windows of either cascade with a similar window of the other, grouped.
  const cv::SimilarRects close(o.group_eps);
  std::vector<cv::Rect> paired;
  for (const cv::Rect& r : *alone_a)
    for (const cv::Rect& t : *alone_b)
      if (close(r, t)) {
        paired.push_back(r);
        break;
      }
  for (const cv::Rect& t : *alone_b)
    for (const cv::Rect& r : *alone_a)
      if (close(t, r)) {
        paired.push_back(t);
        break;
      }
  EXPECT_EQ(Keys(*similar), Keys(GroupWindows(paired, o)));
  ASSERT_EQ(similar->size(), 1u);  // Only the blob both images show.
  EXPECT_NEAR((*similar)[0].box.x, 20 + 1.5 + 3 - 6, 3);
  EXPECT_GT(similar->front().neighbors, 1);
  EXPECT_LE(exact->size(), similar->size());
}

TEST(LocalizeJointCascadeTest, DenseSimilarPairingSearchesTheSecondCascadeNearTheFirstOnly) {
  const Cascade a = CentreCascade(1.0f), b = CentreCascade(1.0f);
  const cv::Mat image_a = Blobs(1, {{20, 20}, {60, 30}, {75, 45}});
  const cv::Mat image_b = Blobs(2, {{23, 21}, {57, 31}, {74, 43}});
  DetectOptions o;
  o.min_neighbors = 0;
  o.grouping = Grouping::kOpenCv;  // min_neighbors 0: the windows themselves.
  o.joint_per_window = true;
  o.joint_similar = true;
  o.dense = true;
  auto alone_a = DetectWindows(a, image_a, nullptr, nullptr, o);
  auto alone_b = DetectWindows(b, image_b, nullptr, nullptr, o);
  auto joint = DetectJoint(a, image_a, b, image_b, o);
  ASSERT_TRUE(alone_a.ok() && alone_b.ok() && joint.ok());
  // The full searches of both, paired: what the search near a's windows must give.
  const cv::SimilarRects close(o.group_eps);
  const auto has_partner = [&](const cv::Rect& r, const std::vector<cv::Rect>& others) {
    return std::any_of(others.begin(), others.end(),
                       [&](const cv::Rect& t) { return close(r, t); });
  };
  std::vector<cv::Rect> paired;
  for (const cv::Rect& r : *alone_a)
    if (has_partner(r, *alone_b)) paired.push_back(r);
  for (const cv::Rect& t : *alone_b)
    if (has_partner(t, *alone_a)) paired.push_back(t);
  ASSERT_GT(paired.size(), 10u);
  std::set<int> widths;
  for (const cv::Rect& r : paired) widths.insert(r.width);
  EXPECT_GT(widths.size(), 2u);  // Several scales.
  EXPECT_EQ(Keys(*joint), Keys(GroupWindows(paired, o)));
}

// The second cascade searched in the rows of the first's detections only
// gives what searching the whole image gives: blobs of the second image
// in other rows (and one a few rows lower than the first's, so its windows
// reach past the first's box) at every scale.
TEST(LocalizeJointCascadeTest, SerialAndSearchesTheSecondCascadeInTheFirstsRowsOnly) {
  const Cascade a = CentreCascade(1.0f);
  DetectOptions o;
  o.min_neighbors = 1;
  const cv::Mat image_a = Blobs(1, {{20, 4}, {60, 8}});
  const cv::Mat image_b = Blobs(2, {{22, 9}, {61, 8}, {40, 45}, {10, 50}});
  o.joint_rows_only = false;
  auto whole = DetectJoint(a, image_a, a, image_b, o);
  o.joint_rows_only = true;
  auto rows = DetectJoint(a, image_a, a, image_b, o);
  ASSERT_TRUE(whole.ok() && rows.ok());
  EXPECT_EQ(whole->size(), 2u);
  EXPECT_EQ(Keys(*rows), Keys(*whole));
  for (const double scale_factor : {1.05, 1.3}) {
    o.scale_factor = scale_factor;
    o.joint_rows_only = false;
    whole = DetectJoint(a, image_a, a, image_b, o);
    o.joint_rows_only = true;
    rows = DetectJoint(a, image_a, a, image_b, o);
    ASSERT_TRUE(whole.ok() && rows.ok());
    EXPECT_FALSE(whole->empty());
    EXPECT_EQ(Keys(*rows), Keys(*whole)) << scale_factor;
  }
}

TEST(LocalizeJointCascadeTest, SerialAndNeedsOverlappingDetectionsOfBothCascades) {
  const Cascade a = CentreCascade(1.0f);
  DetectOptions o;
  o.max_size = {12, 12};
  o.min_neighbors = 1;
  const cv::Mat image_a = Blobs(1, {{20, 20}, {60, 30}});
  const cv::Mat image_b = Blobs(2, {{22, 21}, {40, 10}});
  auto first = Detect(a, image_a, o);
  auto second = Detect(a, image_b, o);
  auto joint = DetectJoint(a, image_a, a, image_b, o);
  ASSERT_TRUE(first.ok() && second.ok() && joint.ok());
  ASSERT_EQ(first->size(), 2u);
  ASSERT_EQ(second->size(), 2u);
  // One pair overlaps by IoU >= 0.4 (the blobs 2 pixels apart): one joint
  // detection, the average of the two boxes, with the smaller count.
  ASSERT_EQ(joint->size(), 1u);
  const Detection* da = nullptr;
  const Detection* db = nullptr;
  for (const Detection& d : *first)
    if (d.box.x < 40) da = &d;
  for (const Detection& d : *second)
    if (d.box.y > 15) db = &d;
  ASSERT_TRUE(da && db);
  EXPECT_EQ((*joint)[0].box,
            cv::Rect((da->box.x + db->box.x) / 2, (da->box.y + db->box.y) / 2,
                     (da->box.width + db->box.width) / 2, (da->box.height + db->box.height) / 2));
  EXPECT_EQ((*joint)[0].neighbors, std::min(da->neighbors, db->neighbors));
  o.joint_overlap = 1.0;  // Only identical boxes would pair.
  auto strict = DetectJoint(a, image_a, a, image_b, o);
  ASSERT_TRUE(strict.ok());
  EXPECT_EQ(strict->size(), da->box == db->box ? 1u : 0u);
}

// The second cascade runs only to confirm the first one's detections:
// none, and the joint result is empty whatever the second image holds; its
// inputs are checked all the same.
TEST(LocalizeJointCascadeTest, SerialWithoutFirstDetectionsIsEmptyButChecksTheSecond) {
  const Cascade a = CentreCascade(1.0f);
  DetectOptions o;
  o.max_size = {12, 12};
  o.min_neighbors = 1;
  const cv::Mat empty_a = Blobs(1, {});
  const cv::Mat image_b = Blobs(2, {{22, 21}, {40, 10}});
  auto first = Detect(a, empty_a, o);
  auto second = Detect(a, image_b, o);
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_TRUE(first->empty());
  EXPECT_EQ(second->size(), 2u);
  auto joint = DetectJoint(a, empty_a, a, image_b, o);
  ASSERT_TRUE(joint.ok()) << joint.status();
  EXPECT_TRUE(joint->empty());
  Cascade broken = a;
  broken.stages.clear();
  EXPECT_EQ(DetectJoint(a, empty_a, broken, image_b, o).status().code(),
            absl::StatusCode::kInvalidArgument);
  cv::Mat wrong_type;
  image_b.convertTo(wrong_type, CV_16U);
  EXPECT_EQ(DetectJoint(a, empty_a, a, wrong_type, o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LocalizeDetectTest, MaxStagesUsesTheFirstStagesOnly) {
  Cascade c = CentreCascade(1.0f);
  Stage reject = c.stages[0];
  reject.trees[0].leaves = {-1.f, -1.f};  // Rejects every window.
  c.stages.push_back(reject);
  const cv::Mat image = Blobs(1, {{20, 20}, {60, 30}});
  DetectOptions o;
  o.max_size = {12, 12};
  auto all = DetectWindows(c, image, nullptr, nullptr, o);
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE(all->empty());
  o.max_stages = 1;
  auto first = DetectWindows(c, image, nullptr, nullptr, o);
  ASSERT_TRUE(first.ok());
  DetectOptions single_scale;
  single_scale.max_size = {12, 12};
  auto reference = DetectWindows(CentreCascade(1.0f), image, nullptr, nullptr, single_scale);
  ASSERT_TRUE(reference.ok());
  EXPECT_FALSE(first->empty());
  EXPECT_EQ(*first, *reference);
  o.max_stages = 5;  // More than the cascade has: all of them.
  auto more = DetectWindows(c, image, nullptr, nullptr, o);
  ASSERT_TRUE(more.ok());
  EXPECT_TRUE(more->empty());
  o.max_stages = -1;
  EXPECT_EQ(DetectWindows(c, image, nullptr, nullptr, o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LocalizeDetectTest, DenseSearchTestsEveryPositionOfEveryScale) {
  const Cascade c = CentreCascade(1.0f);
  const cv::Mat image = Blobs(1, {{20, 20}, {60, 30}});
  DetectOptions o;
  auto sparse = DetectWindows(c, image, nullptr, nullptr, o);
  o.dense = true;
  auto dense = DetectWindows(c, image, nullptr, nullptr, o);
  ASSERT_TRUE(sparse.ok() && dense.ok());
  // Every window of the OpenCV scheme (even positions below scale 2) and
  // the odd positions between them.
  EXPECT_TRUE(std::includes(dense->begin(), dense->end(), sparse->begin(), sparse->end(),
                            [](const cv::Rect& p, const cv::Rect& q) {
                              return std::tie(p.y, p.x, p.width) < std::tie(q.y, q.x, q.width);
                            }));
  EXPECT_GT(dense->size(), sparse->size());
  const auto odd = std::count_if(dense->begin(), dense->end(), [](const cv::Rect& r) {
    return r.width == 12 && (r.x % 2 == 1 || r.y % 2 == 1);
  });
  EXPECT_GT(odd, 0);
  for (const cv::Rect& r : *sparse) {
    if (r.width != 12) continue;
    EXPECT_TRUE(r.x % 2 == 0 && r.y % 2 == 0);
  }
}

TEST(LocalizeDetectTest, GroupingJointSimilarAndMaxStagesAreOptionKeys) {
  LocalizeOptions o;
  ASSERT_TRUE(
      SetLocalizeOptions({{"grouping", "area"}, {"joint_similar", "1"}, {"max_stages", "7"}}, &o)
          .ok());
  EXPECT_EQ(o.detect.grouping, Grouping::kArea);
  EXPECT_TRUE(o.detect.joint_similar);
  EXPECT_EQ(o.detect.max_stages, 7);
  const OptionMap map = LocalizeOptionsMap(o);
  EXPECT_EQ(map.at("grouping"), "area");
  EXPECT_EQ(map.at("joint_similar"), "true");
  EXPECT_EQ(map.at("max_stages"), "7");
  LocalizeOptions m;
  ASSERT_TRUE(SetLocalizeOptions({{"grouping", "mode"}}, &m).ok());
  EXPECT_EQ(m.detect.grouping, Grouping::kMode);
  EXPECT_EQ(LocalizeOptionsMap(m).at("grouping"), "mode");
  EXPECT_EQ(SetLocalizeOptions({{"grouping", "modes"}}, &o).message(),
            "grouping: malformed value 'modes'");
  EXPECT_EQ(SetLocalizeOptions({{"max_stages", "-1"}}, &o).message(),
            "detect max_stages must be >= 0");
  LocalizeOptions v;
  ASSERT_TRUE(
      SetLocalizeOptions(
          {{"dense", "1"}, {"verify_min_fitness", "0.6"}, {"verify_max_free_space", "0.4"}}, &v)
          .ok());
  EXPECT_TRUE(v.detect.dense);
  EXPECT_EQ(v.verify_min_fitness, 0.6);
  EXPECT_EQ(v.verify_max_free_space, 0.4);
  EXPECT_EQ(SetLocalizeOptions({{"verify_min_fitness", "1.5"}}, &v).message(),
            "localize verify_min_fitness must be in [0, 1]");
}

}  // namespace
}  // namespace percept::localize
