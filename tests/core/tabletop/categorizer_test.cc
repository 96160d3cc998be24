// The categorizer end to end on synthetic scenes: flat wide boxes against
// tall narrow ones, features, the stored form, and bad input.
#include "core/tabletop/categorizer.h"

#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "core/tabletop/scoring.h"
#include "tests/core/tabletop/synthetic_scene.h"

namespace percept::tabletop {
namespace {

using testing::MakeScene;
using testing::SyntheticBox;

// Scene k: a flat box (category 0) and a tall one (category 1), sizes jittered.
testing::SyntheticScene Scene(int k) {
  const float j = 0.01f * static_cast<float>(k % 4);
  return MakeScene(1.0f,
                   {{{-0.25f, 0.05f * (k % 3), 0}, {0.16f + j, 0.12f, 0.04f + j / 2}},
                    {{0.2f, -0.05f * (k % 2), 0}, {0.05f, 0.05f + j, 0.2f + j}}},
                   static_cast<uint32_t>(k + 1));
}

struct Data {
  std::vector<testing::SyntheticScene> scenes;
  std::vector<TrainingView> views;
};

Data TrainingData(int n) {
  Data d;
  for (int k = 0; k < n; ++k) d.scenes.push_back(Scene(k));
  for (const auto& s : d.scenes) {
    TrainingView v;
    v.cloud = &s.cloud;
    v.instance = s.instance;
    for (int32_t id : s.instance) v.category.push_back(id);  // Box k is category k.
    v.source = "synthetic";
    d.views.push_back(std::move(v));
  }
  return d;
}

TEST(Features, DescribeABoxStandingOnTheTable) {
  const auto scene = MakeScene(1.0f, {{{0, 0, 0}, {0.1f, 0.1f, 0.2f}}});
  auto seg = Segment(scene.cloud, {});
  ASSERT_TRUE(seg.ok());
  ASSERT_EQ(seg->objects.size(), 1u);
  auto f = ComputeFeatures(scene.cloud, *seg, {}, {});
  ASSERT_TRUE(f.ok()) << f.status();
  const auto& a = (*f)[0].attributes;
  EXPECT_NEAR(a.at("max_height"), 0.2, 0.01);
  EXPECT_NEAR(a.at("base_area"), 0.01, 0.004);  // 10 x 10 cm footprint, 1 cm cells.
  EXPECT_NEAR(a.at("volume"), 0.002, 0.0008);
  EXPECT_NEAR(a.at("above_share"), 1.0, 0.01);
  EXPECT_EQ(a.count("temperature_difference"), 0u);  // No thermal data.
  EXPECT_EQ(a.count("zero_confidence_share"), 0u);   // No confidence field.
  EXPECT_GT(a.at("longness"), a.at("thickness"));
}

// A table (1 m, 5 mm grid) with a round object standing at the origin: the
// half of its side facing the sensor (at -y) sampled on 5 mm rings, its
// radius at height z given by `radius`.
template <typename Radius>
cloud::PointCloud RoundObjectScene(float height, Radius radius) {
  cloud::Points points;
  for (float x = -0.5f; x <= 0.5f; x += 0.005f) {
    for (float y = -0.5f; y <= 0.5f; y += 0.005f) points.push_back({x, y, 0});
  }
  for (float z = 0.003f; z <= height; z += 0.005f) {
    const float r = radius(z);
    const int steps = static_cast<int>(M_PI * r / 0.005f);
    for (int k = 0; k <= steps; ++k) {
      const float a = static_cast<float>(M_PI) * (1 + static_cast<float>(k) / steps);
      points.push_back({r * std::cos(a), r * std::sin(a), z});
    }
  }
  cloud::PointCloud cloud = cloud::FromPoints(points);
  cloud.sensor_origin.translation() = Eigen::Vector3d(0, -0.8, 0.9);
  return cloud;
}

absl::StatusOr<std::map<std::string, double>> OnlyObjectAttributes(const cloud::PointCloud& cloud) {
  auto seg = Segment(cloud, {});
  if (!seg.ok()) return seg.status();
  if (seg->objects.size() != 1) return absl::InternalError("not one object");
  auto f = ComputeFeatures(cloud, *seg, {}, {});
  if (!f.ok()) return f.status();
  return (*f)[0].attributes;
}

TEST(Features, FacetShareTellsABoxsFacesFromACylindersSide) {
  const auto box = MakeScene(1.0f, {{{0, 0, 0}, {0.08f, 0.06f, 0.1f}}});
  auto flat = OnlyObjectAttributes(box.cloud);
  ASSERT_TRUE(flat.ok()) << flat.status();
  EXPECT_GT(flat->at("facet_share"), 0.9);
  auto round = OnlyObjectAttributes(RoundObjectScene(0.1f, [](float) { return 0.04f; }));
  ASSERT_TRUE(round.ok()) << round.status();
  // Azimuths spread evenly over 180 degrees: two 30-degree windows 90
  // degrees apart hold a third of them.
  EXPECT_NEAR(round->at("facet_share"), 1.0 / 3, 0.1);
}

TEST(Features, TopWidthRatioSeesABottlesNeck) {
  auto mug = OnlyObjectAttributes(RoundObjectScene(0.1f, [](float) { return 0.04f; }));
  ASSERT_TRUE(mug.ok()) << mug.status();
  EXPECT_NEAR(mug->at("top_width_ratio"), 1.0, 0.1);
  const float h = 0.28f;
  auto bottle = OnlyObjectAttributes(RoundObjectScene(h, [h](float z) {
    if (z < 0.6f * h) return 0.04f;
    if (z < 0.8f * h) return 0.04f * (1 - 0.6f * (z / h - 0.6f) / 0.2f);
    return 0.016f;
  }));
  ASSERT_TRUE(bottle.ok()) << bottle.status();
  // The top quarter is the neck (0.4 of the body's radius) and the taper.
  EXPECT_LT(bottle->at("top_width_ratio"), 0.6);
  EXPECT_GT(bottle->at("top_width_ratio"), 0.3);
}

TEST(Features, NoSideShapeForAnObjectUnderThreeCentimetres) {
  auto flat = OnlyObjectAttributes(MakeScene(1.0f, {{{0, 0, 0}, {0.1f, 0.1f, 0.025f}}}).cloud);
  ASSERT_TRUE(flat.ok()) << flat.status();
  EXPECT_EQ(flat->count("top_width_ratio"), 0u);
  EXPECT_EQ(flat->count("facet_share"), 0u);
}

TEST(Features, RelationsGoFromTheMainComponentToEachOther) {
  // A 20 cm box: its points below near_height (2 cm) are a `near`
  // component, the rest the larger `outside` one, which lies above it.
  const auto scene = MakeScene(1.0f, {{{0, 0, 0}, {0.1f, 0.1f, 0.2f}}});
  auto seg = Segment(scene.cloud, {});
  ASSERT_TRUE(seg.ok());
  ASSERT_EQ(seg->objects.size(), 1u);
  auto f = ComputeFeatures(scene.cloud, *seg, {}, {});
  ASSERT_TRUE(f.ok()) << f.status();
  const ObjectFeatures& o = (*f)[0];
  ASSERT_GE(o.components.size(), 2u);
  ASSERT_EQ(o.relations.size(), o.components.size() - 1);
  size_t main = 0;
  for (size_t k = 1; k < o.components.size(); ++k) {
    if (o.components[k].points > o.components[main].points) main = k;
  }
  EXPECT_EQ(o.components[main].role, PointRole::kOutside);
  for (const ComponentRelation& r : o.relations) {
    EXPECT_EQ(r.first, static_cast<int>(main));
    EXPECT_NE(r.second, static_cast<int>(main));
    if (o.components[r.second].role == PointRole::kNear) {
      EXPECT_EQ(r.level, "above");
    }
  }
}

TEST(Categorizer, LearnsFlatAgainstTallBoxesAndRoundTripsThroughProto) {
  const Data train = TrainingData(8);
  auto c = Categorizer::Train(train.views, {"flat", "tall"}, DefaultDeclarations(), {});
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->classes(), (std::vector<std::string>{"flat", "tall", "ambiguous"}));
  v1::BlnParams params;
  c->ToProto(&params);
  auto loaded = Categorizer::FromProto(params);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  for (int k = 20; k < 24; ++k) {
    const auto scene = Scene(k);
    auto result = c->Categorize(scene.cloud, {});
    auto again = loaded->Categorize(scene.cloud, {});
    ASSERT_TRUE(result.ok() && again.ok());
    ASSERT_EQ(result->objects.size(), 2u);
    for (size_t i = 0; i < result->objects.size(); ++i) {
      const auto& o = result->objects[i];
      const int32_t truth = MatchInstance(o.candidate->indices, scene.instance);
      EXPECT_EQ(o.category, truth) << "scene " << k;
      EXPECT_GT(o.confidence, 0.5);
      for (size_t p = 0; p < o.posterior.size(); ++p) {
        EXPECT_NEAR(o.posterior[p], again->objects[i].posterior[p], 1e-12);
      }
      EXPECT_FALSE(o.evidence.empty());
    }
  }
}

// A class with two appearance modes (opaque and glass bottles) against one
// with one (glasses): with the observed `appearance` as a parent of the
// attribute (data/bln/tabletop.bln's 3D fragments), each mode has its own
// height distribution. Counts with Laplace 1, exact:
//   bottle: 4 opaque tall, 2 low-confidence short; glass: 1 opaque short,
//   3 low-confidence short.
//   P(bottle) = 7/12, P(glass) = 5/12
//   P(low | bottle) = 3/8, P(low | glass) = 4/6
//   P(short | bottle, low) = 3/4, P(short | glass, low) = 4/5
//   P(tall | bottle, opaque) = 5/6, P(tall | glass, opaque) = 1/3
TEST(Categorizer, AppearanceIsAParentOfTheAttributes) {
  const std::string declarations = R"(type object component ellipse
function objectT(object) : classes
query objectT
function max_height(object) : learned
function appearance(object) : {opaque, low_confidence}
fragment objectT(O)
fragment appearance(O) | objectT(O)
fragment max_height(O) | objectT(O), appearance(O)
)";
  const auto object = [](int category, double height, bool low) {
    LabeledObject o;
    o.category = category;
    o.features.attributes["max_height"] = height;
    o.features.labels["appearance"] = low ? "low_confidence" : "opaque";
    return o;
  };
  std::vector<std::vector<LabeledObject>> views(1);
  for (double h : {0.30, 0.31, 0.32, 0.33}) views[0].push_back(object(0, h, false));
  for (double h : {0.10, 0.11}) views[0].push_back(object(0, h, true));
  views[0].push_back(object(1, 0.12, false));
  for (double h : {0.10, 0.11, 0.12}) views[0].push_back(object(1, h, true));
  CategorizerOptions options;
  options.ambiguous_class = "";
  options.discretizer.max_clusters = 2;
  auto c = Categorizer::TrainOnObjects(views, {"bottle", "glass"}, declarations, options);
  ASSERT_TRUE(c.ok()) << c.status();
  const auto posterior = [&](double height, bool low) {
    ObjectFeatures f = object(0, height, low).features;
    auto r = c->Infer({f});
    EXPECT_TRUE(r.ok()) << r.status();
    EXPECT_EQ((*r)[0].evidence.at("appearance(o0)"), low ? "low_confidence" : "opaque");
    return (*r)[0].posterior[0];  // P(bottle).
  };
  const double low_short_bottle = 7.0 / 12 * 3.0 / 8 * 3.0 / 4;
  const double low_short_glass = 5.0 / 12 * 4.0 / 6 * 4.0 / 5;
  EXPECT_NEAR(posterior(0.105, true), low_short_bottle / (low_short_bottle + low_short_glass),
              1e-12);
  const double opaque_tall_bottle = 7.0 / 12 * 5.0 / 8 * 5.0 / 6;
  const double opaque_tall_glass = 5.0 / 12 * 2.0 / 6 * 1.0 / 3;
  EXPECT_NEAR(posterior(0.315, false),
              opaque_tall_bottle / (opaque_tall_bottle + opaque_tall_glass), 1e-12);
  // A model file without `appearance` grounds no node for it: the label is
  // ignored and the height alone decides (P(short | bottle) = 3/8,
  // P(short | glass) = 5/6).
  const std::string plain = R"(type object component ellipse
function objectT(object) : classes
query objectT
function max_height(object) : learned
fragment objectT(O)
fragment max_height(O) | objectT(O)
)";
  auto naive = Categorizer::TrainOnObjects(views, {"bottle", "glass"}, plain, options);
  ASSERT_TRUE(naive.ok()) << naive.status();
  auto r = naive->Infer({object(0, 0.105, true).features});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ((*r)[0].evidence.count("appearance(o0)"), 0u);
  EXPECT_NEAR((*r)[0].posterior[0], 7.0 / 12 * 3.0 / 8 / (7.0 / 12 * 3.0 / 8 + 5.0 / 12 * 5.0 / 6),
              1e-12);
}

TEST(Categorizer, ASceneWithoutATableHasNoObjects) {
  const Data train = TrainingData(4);
  auto c = Categorizer::Train(train.views, {"flat", "tall"}, DefaultDeclarations(), {});
  ASSERT_TRUE(c.ok()) << c.status();
  auto result = c->Categorize(MakeScene(0, {}).cloud, {});
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_FALSE(result->segmentation.table_found);
  EXPECT_TRUE(result->objects.empty());
}

TEST(Categorizer, RejectsBadInputNamingIt) {
  Data train = TrainingData(2);
  train.views[0].instance.pop_back();
  auto c = Categorizer::Train(train.views, {"flat", "tall"}, DefaultDeclarations(), {});
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("instance"), std::string::npos) << c.status();
  auto bad = CategorizerOptions::FromParameters({{"laplace", "-1"}});
  EXPECT_FALSE(bad.ok());
  EXPECT_FALSE(CategorizerOptions::FromParameters({{"no_such_key", "1"}}).ok());
  const Data good = TrainingData(2);
  EXPECT_FALSE(Categorizer::Train(good.views, {"flat", "tall"}, "type x\n", {}).ok());
  // A colour image of the wrong pixel type.
  const auto scene = Scene(0);
  auto seg = Segment(scene.cloud, {});
  ASSERT_TRUE(seg.ok());
  SceneImages images;
  images.color = CameraImage{cv::Mat(10, 10, CV_32FC1), 5, 5, 5, 5};
  EXPECT_FALSE(ComputeFeatures(scene.cloud, *seg, images, {}).ok());
}

TEST(Categorizer, OptionsRoundTripThroughParameters) {
  auto o = CategorizerOptions::FromParameters(
      {{"without", "2d,relations"}, {"up", "0,0,1"}, {"laplace", "0.5"}});
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->without, (std::vector<std::string>{"2d", "relations"}));
  auto again = CategorizerOptions::FromParameters(o->ToParameters());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->ToParameters(), o->ToParameters());
}

TEST(Categorizer, OnlySegmentationOptionsChangePerRequest) {
  auto trained = CategorizerOptions::FromParameters({{"laplace", "0.5"}, {"near_height", "0.03"}});
  ASSERT_TRUE(trained.ok());
  auto seg = trained->SegmentationFor({{"up", "0,0,1"}, {"flying_pixel_jump", "0"}});
  ASSERT_TRUE(seg.ok()) << seg.status();
  EXPECT_EQ(seg->up, Eigen::Vector3f::UnitZ());
  EXPECT_EQ(seg->flying_pixel_jump, 0);
  EXPECT_DOUBLE_EQ(seg->near_height, 0.03);  // Kept from training.
  EXPECT_EQ(trained->SegmentationFor({{"laplace", "2"}}).status().message(),
            "'laplace' cannot be set per request (known: up, plane_distance, near_height, "
            "cluster_tolerance, min_cluster_points, min_component_points, use_amplitude, "
            "range_compensated_amplitude, flying_pixel_jump, low_confidence_share, "
            "low_confidence_depth, amplitude_components, low_confidence_ray_height, "
            "component_smooth_deg; the others are fixed by "
            "training)");
  EXPECT_EQ(trained->SegmentationFor({{"plane_distance", "-1"}}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace percept::tabletop
