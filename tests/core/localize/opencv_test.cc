// OpenCV interoperability: our cascades exported as OpenCV cascade XML find
// the same windows with cv::CascadeClassifier as with our detector, and
// OpenCV's own (old-format tree) cascades imported into ours find the same
// faces as cv::CascadeClassifier on OpenCV's test images.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "core/localize/detect.h"
#include "core/localize/opencv_xml.h"

namespace percept::localize {
namespace {

std::vector<cv::Rect> Sorted(std::vector<cv::Rect> r) {
  std::sort(r.begin(), r.end(), [](const cv::Rect& a, const cv::Rect& b) {
    return std::tie(a.y, a.x, a.width, a.height) < std::tie(b.y, b.x, b.width, b.height);
  });
  return r;
}

std::vector<cv::Rect> OpenCvWindows(cv::CascadeClassifier& c, const cv::Mat& image,
                                    int min_neighbors) {
  std::vector<cv::Rect> found;
  c.detectMultiScale(image, found, 1.1, min_neighbors, 0);
  return Sorted(found);
}

std::vector<cv::Rect> OurWindows(const Cascade& c, const cv::Mat& image, int min_neighbors) {
  DetectOptions o;
  o.min_neighbors = min_neighbors;
  std::vector<cv::Rect> rects;
  if (min_neighbors == 0) {
    auto windows = DetectWindows(c, image, nullptr, nullptr, o);
    EXPECT_TRUE(windows.ok()) << windows.status();
    if (windows.ok()) rects = *windows;
  } else {
    auto found = Detect(c, image, o);
    EXPECT_TRUE(found.ok()) << found.status();
    if (found.ok())
      for (const Detection& d : *found) rects.push_back(d.box);
  }
  return Sorted(rects);
}

std::string SharedData() {
  const char* d = std::getenv("PERCEPT_SHARED_DATA");
  return d ? d : "";
}

// A cascade trained here on discs (a few stages), then exported.
Cascade DiscCascade() {
  std::mt19937_64 rng(11);
  const auto disc = [&](int size) {
    cv::Mat m(size, size, CV_8U);
    std::normal_distribution<double> noise(0, 8);
    const double c = (size - 1) / 2.0, r = size * 0.3;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x)
        m.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(
            ((x - c) * (x - c) + (y - c) * (y - c) < r * r ? 200 : 60) + noise(rng));
    return m;
  };
  const auto clutter = [&](int w, int h) {
    cv::Mat m(h, w, CV_8U), b;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>(rng() % 256);
    cv::blur(m, b, cv::Size(3, 3));
    return b;
  };
  std::vector<cv::Mat> pos;
  for (int i = 0; i < 80; ++i) pos.push_back(disc(12));
  std::vector<NegativeImage> neg;
  for (int i = 0; i < 10; ++i) neg.push_back({clutter(60, 60), {}});
  TrainOptions o;
  o.width = o.height = 12;
  o.max_stages = 3;
  o.features_per_stage = 2000;
  o.splits = 2;
  auto c = TrainCascade(pos, neg, o, {});
  EXPECT_TRUE(c.ok()) << c.status();
  return *c;
}

TEST(LocalizeOpenCvCascadeTest, ExportedCascadeFindsTheSameWindowsInCvCascadeClassifier) {
  const Cascade ours = DiscCascade();
  ASSERT_TRUE(ours.HasTilted() || !ours.HasTilted());
  const std::string path =
      (std::filesystem::temp_directory_path() / "percept_disc_cascade.xml").string();
  ASSERT_TRUE(WriteOpenCvCascade(ours, path).ok());
  cv::CascadeClassifier cv_cascade;
  ASSERT_TRUE(cv_cascade.load(path));
  std::mt19937_64 rng(12);
  for (int k = 0; k < 3; ++k) {
    cv::Mat scene(90, 120, CV_8U), blurred;
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 120; ++x) scene.at<uint8_t>(y, x) = static_cast<uint8_t>(rng() % 256);
    cv::blur(scene, blurred, cv::Size(3, 3));
    cv::circle(blurred, cv::Point(40 + 20 * k, 45), 6 + 3 * k, cv::Scalar(210), cv::FILLED);
    const auto mine = OurWindows(ours, blurred, 0);
    EXPECT_FALSE(mine.empty());
    EXPECT_EQ(mine, OpenCvWindows(cv_cascade, blurred, 0)) << "image " << k;
    EXPECT_EQ(OurWindows(ours, blurred, 2), OpenCvWindows(cv_cascade, blurred, 2)) << "image " << k;
  }
  // And it reads back to the same cascade.
  auto back = ReadOpenCvCascade(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->stages.size(), ours.stages.size());
  EXPECT_EQ(back->features.size(), ours.features.size());
  for (size_t s = 0; s < ours.stages.size(); ++s)
    EXPECT_NEAR(back->stages[s].threshold, ours.stages[s].threshold, 1e-6);
}

class LocalizeOpenCvFaceTest : public ::testing::TestWithParam<const char*> {};

TEST_P(LocalizeOpenCvFaceTest, ImportedTreeCascadeMatchesCvCascadeClassifier) {
  if (SharedData().empty()) GTEST_SKIP() << "PERCEPT_SHARED_DATA not set";
  const std::string dir = SharedData() + "/cascades/";
  const std::string file = dir + GetParam();
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found";
  auto ours = ReadOpenCvCascade(file);
  ASSERT_TRUE(ours.ok()) << ours.status();
  cv::CascadeClassifier theirs;
  ASSERT_TRUE(theirs.load(file));
  int total = 0;
  for (const char* image : {"audrybt1.png", "karen-and-rob.png", "er.png", "mona-lisa.png"}) {
    cv::Mat grey = cv::imread(dir + image, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(grey.empty()) << image;
    if (grey.cols > 400)
      cv::resize(grey, grey, cv::Size(400, grey.rows * 400 / grey.cols), 0, 0, cv::INTER_AREA);
    cv::equalizeHist(grey, grey);
    const auto mine = OurWindows(*ours, grey, 3);
    EXPECT_EQ(mine, OpenCvWindows(theirs, grey, 3)) << image;
    EXPECT_EQ(OurWindows(*ours, grey, 0), OpenCvWindows(theirs, grey, 0)) << image;
    total += static_cast<int>(mine.size());
  }
  EXPECT_GT(total, 0);
}

INSTANTIATE_TEST_SUITE_P(SharedCascades, LocalizeOpenCvFaceTest,
                         ::testing::Values("haarcascade_frontalface_alt_tree.xml",
                                           "haarcascade_eye_tree_eyeglasses.xml"));

TEST(LocalizeOpenCvCascadeTest, MalformedCascadesGiveClearErrors) {
  const auto code = [](const std::string& xml) { return ParseOpenCvCascade(xml).status(); };
  EXPECT_EQ(code("").code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code("<?xml version=\"1.0\"?><opencv_storage><cascade>").code(),
            absl::StatusCode::kInvalidArgument);
  const std::string head = "<?xml version=\"1.0\"?><opencv_storage><c>";
  const std::string tail = "</c></opencv_storage>";
  EXPECT_NE(code(head + "<width>3</width>" + tail).message().find("neither format"),
            std::string::npos);
  EXPECT_NE(code(head + "<stageType>BOOST</stageType><featureType>LBP</featureType>" + tail)
                .message()
                .find("HAAR"),
            std::string::npos);
  const std::string feature =
      "<features><_><rects><_>0 0 4 4 -1.</_><_>0 0 2 4 "
      "2.</_></rects><tilted>0</tilted></_></features>";
  const std::string good_stage =
      "<stages><_><maxWeakCount>1</maxWeakCount><stageThreshold>0.</"
      "stageThreshold><weakClassifiers><_>"
      "<internalNodes>0 -1 0 0.5</internalNodes><leafValues>-1. "
      "1.</leafValues></_></weakClassifiers></_></stages>";
  const std::string new_head = head +
                               "<stageType>BOOST</stageType><featureType>HAAR</"
                               "featureType><height>8</height><width>8</width>";
  EXPECT_TRUE(ParseOpenCvCascade(new_head + good_stage + feature + tail).ok());
  std::string bad_feature = good_stage;
  bad_feature.replace(bad_feature.find("0 -1 0 0.5"), 10, "0 -1 7 0.5");
  EXPECT_NE(code(new_head + bad_feature + feature + tail).message().find("feature index 7"),
            std::string::npos);
  std::string bad_leaf = good_stage;
  bad_leaf.replace(bad_leaf.find("0 -1 0 0.5"), 10, "0 -5 0 0.5");
  EXPECT_NE(code(new_head + bad_leaf + feature + tail).message().find("leaf 5"), std::string::npos);
  std::string bad_nodes = good_stage;
  bad_nodes.replace(bad_nodes.find("0 -1 0 0.5"), 10, "0 -1 0");
  EXPECT_NE(code(new_head + bad_nodes + feature + tail).message().find("groups of 4"),
            std::string::npos);
  std::string outside = feature;
  outside.replace(outside.find("0 0 4 4 -1."), 11, "0 0 9 4 -1.");
  EXPECT_NE(code(new_head + good_stage + outside + tail).message().find("outside"),
            std::string::npos);
  EXPECT_EQ(ReadOpenCvCascade("/nonexistent/cascade.xml").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace percept::localize
