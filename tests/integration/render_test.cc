// The cloud renderer of `percept render` / `percept label --png` and how it
// finds a cloud's classes.
#include "clients/cli/render.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "clients/cli/classes.h"

namespace percept::render {
namespace {

// A 20 x 10 m ground plane (class 0) and a 20 x 6 m wall (class 1) on its
// far edge, points every 10 cm.
Classes Scene(cloud::Points* points) {
  Classes classes{{}, {"ground", "facade"}};
  for (float x = 0; x < 20; x += 0.1f) {
    for (float y = 0; y < 10; y += 0.1f) {
      points->emplace_back(x, y, 0.0f);
      classes.labels.push_back(0);
    }
    for (float z = 0.1f; z < 6; z += 0.1f) {
      points->emplace_back(x, 10.0f, z);
      classes.labels.push_back(1);
    }
  }
  return classes;
}

// Pixels whose colour is `base` darkened by the shading (fog, eye-dome).
int ShadesOf(const cv::Mat3b& image, cv::Vec3b base) {
  const cv::Vec3f b(base[0], base[1], base[2]);
  int count = 0;
  for (const cv::Vec3b& p : image) {
    const cv::Vec3f v(p[0], p[1], p[2]);
    const float k = v.dot(b) / b.dot(b);
    if (k > 0.4f && k < 1.05f && cv::norm(v - k * b) < 4) ++count;
  }
  return count;
}

TEST(RenderTest, ColoursEveryClassWithItsPaletteColour) {
  cloud::Points points;
  const Classes classes = Scene(&points);
  Options options;
  options.legend = false;
  auto image = Render(points, &classes, options);
  ASSERT_TRUE(image.ok()) << image.status();
  EXPECT_EQ(image->cols, 1600);
  const cv::Vec3b background = (*image).at<cv::Vec3b>(0, 0);
  int drawn = 0;
  for (const cv::Vec3b& p : cv::Mat3b(*image)) drawn += p != background;
  const int ground = ShadesOf(*image, ClassColor(0, "ground"));
  const int facade = ShadesOf(*image, ClassColor(1, "facade"));
  EXPECT_GT(drawn, image->rows * image->cols / 10);
  EXPECT_GT(ground, drawn / 5);
  EXPECT_GT(facade, drawn / 10);
  EXPECT_GT(ground + facade, drawn * 9 / 10);
}

TEST(RenderTest, HeightFollowsTheViewWithinTheAspectLimits) {
  cloud::Points points;
  const Classes classes = Scene(&points);
  Options options;
  options.width = 800;
  auto image = Render(points, &classes, options);
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image->cols, 800);
  EXPECT_GE(image->rows, static_cast<int>(800 * options.min_aspect));
  EXPECT_LE(image->rows, static_cast<int>(800 * options.max_aspect));
}

TEST(RenderTest, LegendIsDrawnInACorner) {
  cloud::Points points;
  const Classes classes = Scene(&points);
  Options options;
  options.legend = false;
  auto plain = Render(points, &classes, options);
  options.legend = true;
  auto legend = Render(points, &classes, options);
  ASSERT_TRUE(plain.ok() && legend.ok());
  cv::Mat diff;
  cv::absdiff(*plain, *legend, diff);
  cv::Mat1b changed;
  cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
  cv::Rect box = cv::boundingRect(changed > 0);
  ASSERT_GT(box.area(), 0);
  EXPECT_LT(box.area(), plain->rows * plain->cols / 8);
  const bool left = box.x<plain->cols / 4, right = box.br().x> plain->cols * 3 / 4;
  const bool top = box.y<plain->rows / 4, bottom = box.br().y> plain->rows * 3 / 4;
  EXPECT_TRUE((left || right) && (top || bottom)) << box;
}

TEST(RenderTest, UnlabeledCloudsAreColouredByHeight) {
  cloud::Points points;
  Scene(&points);
  auto image = Render(points, nullptr);
  ASSERT_TRUE(image.ok());
  // Turbo colours from blue (low) to red (high): both ends appear.
  int blue = 0, red = 0;
  for (const cv::Vec3b& p : cv::Mat3b(*image)) {
    if (p[0] > p[2] + 60) ++blue;
    if (p[2] > p[0] + 60) ++red;
  }
  EXPECT_GT(blue, 1000);
  EXPECT_GT(red, 1000);
}

TEST(RenderTest, IsDeterministic) {
  cloud::Points points;
  const Classes classes = Scene(&points);
  auto a = Render(points, &classes), b = Render(points, &classes);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(cv::norm(*a, *b, cv::NORM_INF), 0);
}

TEST(RenderTest, IgnoresNonFinitePointsAndRejectsBadInput) {
  cloud::Points points;
  Classes classes = Scene(&points);
  points.emplace_back(NAN, 0, 0);
  classes.labels.push_back(1);
  EXPECT_TRUE(Render(points, &classes).ok());

  classes.labels.pop_back();
  EXPECT_EQ(Render(points, &classes).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Render({}, nullptr).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Render({Eigen::Vector3f(NAN, 0, 0)}, nullptr).status().code(),
            absl::StatusCode::kInvalidArgument);
  Options bad;
  bad.elevation_deg = 0;
  EXPECT_EQ(Render(points, nullptr, bad).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(RenderTest, ClassColorsAreSemanticForCommonNamesAndDistinctOtherwise) {
  EXPECT_NE(ClassColor(0, "ground"), ClassColor(0, "vegetation"));
  EXPECT_EQ(ClassColor(3, "Ground"), ClassColor(0, "road surface"));
  for (int a = 0; a < 12; ++a) {
    for (int b = a + 1; b < 12; ++b) EXPECT_NE(ClassColor(a, ""), ClassColor(b, "")) << a << b;
  }
}

class ClassesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() /
             ("percept-classes-" + std::to_string(::getpid()) + ".pcd"))
                .string();
    cloud_ = cloud::MakeCloud(4, 1,
                              {{"x", cloud::DataType::kFloat32},
                               {"y", cloud::DataType::kFloat32},
                               {"z", cloud::DataType::kFloat32},
                               {"label", cloud::DataType::kInt32}});
  }
  void TearDown() override { std::filesystem::remove(ClassesSidecarPath(path_)); }

  void SetLabels(const std::vector<double>& labels) {
    cloud_ = *cloud::WithField(cloud_, "label", cloud::DataType::kInt32, labels);
  }

  std::string path_;
  cloud::PointCloud cloud_;
};

TEST_F(ClassesTest, SidecarNamesClassIndices) {
  SetLabels({0, 1, 1, -1});
  ASSERT_TRUE(WriteClassNames(ClassesSidecarPath(path_), {"wire", "pole"}).ok());
  auto classes = ResolveClasses(cloud_, path_, nullptr);
  ASSERT_TRUE(classes.ok() && classes->has_value());
  EXPECT_EQ((*classes)->names, (std::vector<std::string>{"wire", "pole"}));
  EXPECT_EQ((*classes)->labels, (std::vector<int32_t>{0, 1, 1, -1}));
}

TEST_F(ClassesTest, LabelMapMapsRawIdsOrNamesClassIndices) {
  auto map = cloud::LabelMap::Parse("wire 1100\nground 1200-1201\n");
  ASSERT_TRUE(map.ok());
  SetLabels({1100, 1201, 1200, 7});
  auto raw = ResolveClasses(cloud_, path_, &*map);
  ASSERT_TRUE(raw.ok() && raw->has_value());
  EXPECT_EQ((*raw)->labels, (std::vector<int32_t>{0, 1, 1, -1}));
  EXPECT_EQ((*raw)->names, (std::vector<std::string>{"wire", "ground"}));

  SetLabels({1, 0, -1, 1});
  auto indices = ResolveClasses(cloud_, path_, &*map);
  ASSERT_TRUE(indices.ok() && indices->has_value());
  EXPECT_EQ((*indices)->labels, (std::vector<int32_t>{1, 0, -1, 1}));
}

TEST_F(ClassesTest, WithoutNamesEveryDistinctLabelIsAClass) {
  SetLabels({1400, 1100, 1400, -1});
  auto classes = ResolveClasses(cloud_, path_, nullptr);
  ASSERT_TRUE(classes.ok() && classes->has_value());
  ASSERT_EQ((*classes)->names.size(), 2u);
  EXPECT_EQ((*classes)->labels[0], (*classes)->labels[2]);
  EXPECT_NE((*classes)->labels[0], (*classes)->labels[1]);
  EXPECT_EQ((*classes)->labels[3], -1);
  EXPECT_EQ((*classes)->names[(*classes)->labels[0]], "1400");
}

TEST_F(ClassesTest, NoLabelFieldMeansNoClasses) {
  auto classes = ResolveClasses(cloud::FromPoints({{0, 0, 0}}), path_, nullptr);
  ASSERT_TRUE(classes.ok());
  EXPECT_FALSE(classes->has_value());
}

}  // namespace
}  // namespace percept::render
