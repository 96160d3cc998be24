#include <gtest/gtest.h>

#include "core/localize/render.h"

namespace percept::localize {
namespace {

// A wall at x = 4 m in the laser frame, 0.01 m grid, reflectance 0.5.
cloud::PointCloud Wall(bool with_reflectance) {
  cloud::Points points;
  for (float y = -2; y <= 2; y += 0.01f)
    for (float z = -1; z <= 1; z += 0.01f) points.emplace_back(4.f, y, z);
  cloud::PointCloud c = cloud::FromPoints(points);
  if (with_reflectance)
    c = *cloud::WithField(c, "reflectance", cloud::DataType::kFloat32,
                          std::vector<double>(points.size(), 0.5));
  return c;
}

TEST(LocalizeRenderTest, DrawsRangeAndReflectanceThroughTheCentre) {
  RenderOptions o;
  o.cameras = {VirtualCamera{}};
  auto views = Render(Wall(true), o, true);
  ASSERT_TRUE(views.ok()) << views.status();
  ASSERT_EQ(views->size(), 1u);
  const RenderedView& v = (*views)[0];
  EXPECT_NEAR(v.range.at<float>(128, 128), 4.0, 0.01);
  EXPECT_FLOAT_EQ(v.reflectance.at<float>(128, 128), 0.5f);
  EXPECT_EQ(v.reflectance8.at<uint8_t>(128, 128), 128);
  EXPECT_EQ(v.depth8.at<uint8_t>(128, 128),
            static_cast<uint8_t>(std::lround(255 * (1 - 3.7 / 9.7))));
  // The wall is +-2 m wide at 4 m: +-26.6 degrees of the 30-degree half field.
  EXPECT_GT(v.range.at<float>(128, 20), 0);  // 25.9 degrees.
  EXPECT_EQ(v.range.at<float>(128, 8), 0);   // 28.3 degrees.
  // The point drawn at a pixel projects back into it.
  const int index = v.point.at<int>(100, 150);
  ASSERT_GE(index, 0);
  auto points = cloud::ReadPoints(Wall(true));
  Eigen::Vector2d px;
  ASSERT_TRUE(v.Project((*points)[index].cast<double>(), &px, nullptr));
  EXPECT_NEAR(px.x(), 150, 1.5);
  EXPECT_NEAR(px.y(), 100, 1.5);
  // Left in the laser frame (y > 0) is left in the image.
  ASSERT_TRUE(v.Project({4, 1, 0}, &px, nullptr));
  EXPECT_LT(px.x(), 128);
}

TEST(LocalizeRenderTest, ScanWithoutReflectanceIsAnErrorOnlyWhenRequired) {
  const auto missing = Render(Wall(false), {}, true);
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(missing.status().message().find("reflectance"), std::string::npos);
  auto views = Render(Wall(false), {}, false);
  ASSERT_TRUE(views.ok());
  EXPECT_EQ(views->size(), 4u);
}

TEST(LocalizeRenderTest, RejectsBadOptions) {
  RenderOptions o;
  o.cameras[0].hfov_deg = 0;
  EXPECT_EQ(Render(Wall(true), o).status().code(), absl::StatusCode::kInvalidArgument);
  o = {};
  o.far = 0.1;
  EXPECT_EQ(Render(Wall(true), o).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(LocalizeRenderTest, PointsInBoxAreThoseProjectedIntoIt) {
  RenderOptions o;
  o.cameras = {VirtualCamera{}};
  const cloud::PointCloud wall = Wall(true);
  auto views = Render(wall, o);
  ASSERT_TRUE(views.ok());
  auto points = cloud::ReadPoints(wall);
  const cv::Rect box(100, 100, 20, 30);
  const std::vector<int> inside = PointsInBox(*points, (*views)[0], box, 0);
  ASSERT_FALSE(inside.empty());
  for (int i : inside) {
    Eigen::Vector2d px;
    ASSERT_TRUE((*views)[0].Project((*points)[i].cast<double>(), &px, nullptr));
    EXPECT_TRUE(px.x() >= 99.5 && px.x() < 119.5 && px.y() >= 99.5 && px.y() < 129.5);
  }
  // Pixel size at 4 m: 4 / f metres; the box holds its area of the 1 cm grid.
  const double pixel = 4.0 / (*views)[0].camera.focal();
  EXPECT_NEAR(inside.size(), 20 * 30 * pixel * pixel / 1e-4, 0.1 * inside.size());
}

}  // namespace
}  // namespace percept::localize
