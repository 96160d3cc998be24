#include "core/rgbd/frame.h"

#include <gtest/gtest.h>

#include "core/rgbd/hole_filling.h"
#include "tests/core/rgbd/synthetic.h"

namespace percept::rgbd {
namespace {

using testing::SyntheticFrame;

Frame Ramp(int w, int h) {
  return SyntheticFrame(
      w, h,
      [](int u, int v) { return cv::Vec3b(100, static_cast<uint8_t>(u), static_cast<uint8_t>(v)); },
      [](int u, int) { return 1.0f + 0.002f * u; });
}

TEST(Frame, CloudRoundTripRecoversIntrinsicsAndColour) {
  Frame f = Ramp(64, 48);
  f.camera_to_world =
      Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  const cloud::PointCloud c = FrameToCloud(f);
  ASSERT_EQ(c.height, 48u);
  auto back = FrameFromCloud(c);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_NEAR(back->intrinsics.fx, 500, 1e-2);
  EXPECT_NEAR(back->intrinsics.fy, 500, 1e-2);
  EXPECT_NEAR(back->intrinsics.cx, 32, 1e-2);
  EXPECT_NEAR(back->intrinsics.cy, 24, 1e-2);
  const cv::Vec3f p = back->points.at<cv::Vec3f>(10, 20), q = f.points.at<cv::Vec3f>(10, 20);
  EXPECT_NEAR(p[2], q[2], 1e-5);
  EXPECT_EQ(back->color.at<cv::Vec3b>(10, 20), f.color.at<cv::Vec3b>(10, 20));
}

TEST(Frame, AllDepthMissingIsAClearError) {
  const Frame f = SyntheticFrame(
      64, 48, [](int, int) { return cv::Vec3b(1, 2, 3); },
      [](int, int) { return std::numeric_limits<float>::quiet_NaN(); });
  auto r = FrameFromCloud(FrameToCloud(f));
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("no depth"), std::string::npos) << r.status();
  cv::Mat depth = cv::Mat::zeros(48, 64, CV_16UC1);
  auto i = FrameFromImages(f.color, depth, {500, 500, 32, 24});
  ASSERT_EQ(i.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(i.status().message().find("no depth"), std::string::npos);
  // A frame built by hand without depth: hole filling refuses it too.
  EXPECT_EQ(FillDepthHoles(f, {}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Frame, MismatchedSizesAndBadInputAreErrors) {
  const Frame f = Ramp(64, 48);
  cv::Mat depth(40, 64, CV_32FC1, cv::Scalar(1.0));
  auto r = FrameFromImages(f.color, depth, {500, 500, 32, 24});
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("differs"), std::string::npos) << r.status();
  cv::Mat ok(48, 64, CV_32FC1, cv::Scalar(1.0));
  EXPECT_EQ(FrameFromImages(f.color, ok, {0, 500, 32, 24}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(FrameFromImages(cv::Mat(48, 64, CV_8UC1), ok, {500, 500, 32, 24}).status().code(),
            absl::StatusCode::kInvalidArgument);
  auto good = FrameFromImages(f.color, ok, {500, 500, 32, 24});
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(good->ValidDepthPixels(), 64 * 48);
  // Unorganized and colourless clouds.
  cloud::PointCloud c = FrameToCloud(f);
  c.width = static_cast<uint32_t>(c.size());
  c.height = 1;
  c.row_step = c.width * c.point_step;
  EXPECT_EQ(FrameFromCloud(c).status().code(), absl::StatusCode::kInvalidArgument);
  cloud::PointCloud xyz = cloud::MakeCloud(8, 8,
                                           {{"x", cloud::DataType::kFloat32},
                                            {"y", cloud::DataType::kFloat32},
                                            {"z", cloud::DataType::kFloat32}});
  auto no_rgb = FrameFromCloud(xyz);
  ASSERT_EQ(no_rgb.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(no_rgb.status().message().find("rgb"), std::string::npos);
  // Hole filling of a frame whose colour and points disagree.
  Frame bad = f;
  bad.points = bad.points(cv::Rect(0, 0, 32, 24)).clone();
  EXPECT_EQ(FillDepthHoles(bad, {}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(HoleFilling, ReproducesALinearDepthInsideUniformColour) {
  // Depth linear in u is harmonic: the least-squares fill is exact.
  const Frame f = SyntheticFrame(
      80, 60, [](int, int) { return cv::Vec3b(90, 90, 90); },
      [](int u, int v) {
        const bool hole = (u > 20 && u < 50 && v > 15 && v < 40) || (u > 60 && u < 75 && v < 5);
        return hole ? std::numeric_limits<float>::quiet_NaN() : 1.0f + 0.01f * u;
      });
  HoleFillingOptions o;
  o.tolerance = 1e-10;
  o.max_iterations = 5000;
  auto r = FillDepthHoles(f, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->holes, 29 * 24 + 14 * 5);
  EXPECT_EQ(r->frame.ValidDepthPixels(), 80 * 60);
  double worst = 0;
  for (int v = 0; v < 60; ++v) {
    for (int u = 0; u < 80; ++u) {
      const cv::Vec3f p = r->frame.points.at<cv::Vec3f>(v, u);
      worst = std::max(worst, std::abs(p[2] - (1.0 + 0.01 * u)));
      EXPECT_NEAR(p[0], (u - 40) * p[2] / 500, 1e-5);
    }
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(HoleFilling, ColourEdgesStopTheInterpolation) {
  // Left half dark at 1 m, right half bright at 3 m; a hole straddles the
  // colour edge: each side is filled from its own side.
  const Frame f = SyntheticFrame(
      80, 60, [](int u, int) { return u < 40 ? cv::Vec3b(20, 20, 20) : cv::Vec3b(230, 230, 230); },
      [](int u, int v) {
        if (u > 30 && u < 50 && v > 20 && v < 40) return std::numeric_limits<float>::quiet_NaN();
        return u < 40 ? 1.0f : 3.0f;
      });
  auto r = FillDepthHoles(f, {});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->frame.points.at<cv::Vec3f>(30, 35)[2], 1.0, 0.05);
  EXPECT_NEAR(r->frame.points.at<cv::Vec3f>(30, 45)[2], 3.0, 0.05);
}

}  // namespace
}  // namespace percept::rgbd
