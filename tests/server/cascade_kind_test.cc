// The CASCADE kind: its adapter is registered and validates parameters,
// trains from simulated localization scans and from labeled scans, loads
// only consistent models (a malformed cascade is a named error), and a
// runtime localizes a held-out scan's robot and labels its points.
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/cloud/label_map.h"
#include "core/localize/model_proto.h"
#include "core/sim/simulate.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

// A small cascade for the Kurt-like robot from simulated scans (seeds
// 1001..), trained once for the suite.
Parameters TinyParameters() {
  return {{"classes", "kurt"},           {"sim_scans", "16"},    {"stages", "6"},
          {"features_per_stage", "400"}, {"min_neighbors", "1"}, {"max_trees_per_stage", "30"}};
}

const std::vector<std::string>& SimClasses() {
  static const std::vector<std::string> names = {"chair", "kurt", "volksbot", "person"};
  return names;
}

class CascadeKindTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto trained = CascadeKind().Train({}, SimClasses(), TinyParameters(), JobContext{});
    ASSERT_TRUE(trained.ok()) << trained.status();
    model_ = new v1::Model(*std::move(trained));
  }
  static void TearDownTestSuite() { delete model_; }

  static sim::Simulation TestScan(uint64_t seed) {
    sim::SimRequest request;
    request.family = "localization";
    request.sensor = "laser";
    request.seed = seed;
    return *sim::Simulate(request);
  }

  static v1::Model* model_;
};
v1::Model* CascadeKindTest::model_ = nullptr;

TEST(CascadeKind, IsRegisteredAndValidatesParameters) {
  auto kind = FindKind(v1::CASCADE);
  ASSERT_TRUE(kind.ok()) << kind.status();
  EXPECT_EQ((*kind)->kind(), v1::CASCADE);
  EXPECT_TRUE((*kind)->ValidateParameters(TinyParameters()).ok());
  const auto bad = [&](const std::string& key, const std::string& value) {
    return (*kind)->ValidateParameters({{key, value}});
  };
  EXPECT_TRUE(absl::StrContains(bad("nope", "1").message(), "nope"));
  EXPECT_EQ(bad("nope", "1").code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(bad("sim_scans", "-1").code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(bad("sim_fixed_sizes", "2").message(), "sim_fixed_sizes"));
  EXPECT_TRUE((*kind)->ValidateParameters({{"sim_fixed_sizes", "0"}}).ok());
  EXPECT_EQ(bad("stages", "many").code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(bad("min_hit_rate", "2").code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(bad("yaw_starts", "0").code(), absl::StatusCode::kInvalidArgument);
  // Simulated data only when asked for.
  EXPECT_FALSE((*kind)->SimulatedLabelMap({}).has_value());
  auto map = (*kind)->SimulatedLabelMap({{"sim_scans", "2"}});
  ASSERT_TRUE(map.has_value());
  EXPECT_EQ(map->class_names(), SimClasses());
}

TEST_F(CascadeKindTest, TrainsFromSimulatedScans) {
  ASSERT_EQ(model_->params_case(), v1::Model::kCascade);
  const v1::CascadeParams& params = model_->cascade();
  ASSERT_EQ(params.classes_size(), 1);
  EXPECT_EQ(params.classes(0).name(), "kurt");
  EXPECT_EQ(params.classes(0).label(), 1);  // Its index in the class names.
  EXPECT_EQ(params.classes(0).width(), 20u);
  EXPECT_EQ(params.classes(0).samples_size(), 3 * 250);
  EXPECT_GT(params.classes(0).points_size(), 3 * 250);
  EXPECT_EQ(params.training_scans(), 16u);
  const auto& stats = model_->info().training_stats();
  EXPECT_GT(stats.at("positives/kurt"), 20);
  EXPECT_GE(stats.at("stages_depth/kurt"), 1);
  EXPECT_LE(stats.at("stages_depth/kurt"), 6);
}

// Held-out scans (seeds 1..4; training used 1001..1016). The suite's
// cascade is small (6 stages from 50 positives): it finds the robot in one
// of them (seed 3, within 5 mm); there most labeled points are the robot's.
TEST_F(CascadeKindTest, LocalizesTheRobotOfHeldOutScansAndLabelsItsPoints) {
  auto runtime = LoadRuntime(*model_);
  ASSERT_TRUE(runtime.ok()) << runtime.status();
  const localize::LocalizerModel* localizer = (*runtime)->localizer();
  ASSERT_NE(localizer, nullptr);
  ASSERT_TRUE((*runtime)->CanLabel());
  int found = 0, labeled_scans = 0;
  std::string trace;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const sim::Simulation scan = TestScan(seed);
    const sim::Object* kurt = nullptr;
    for (const auto& o : scan.scene.objects)
      if (o.label == 11) kurt = &o;
    ASSERT_NE(kurt, nullptr);
    auto result = localize::Localize(localizer->classes, scan.output.cloud, localizer->options,
                                     CancelToken());
    ASSERT_TRUE(result.ok()) << result.status();
    double nearest = 1e9;
    for (const auto& l : result->objects)
      if (l.localized)
        nearest = std::min(nearest, (l.pose.translation() - kurt->pose.translation()).norm());
    found += nearest < 0.15;
    auto labeling = (*runtime)->Label(scan.output.cloud, CancelToken());
    ASSERT_TRUE(labeling.ok()) << labeling.status();
    ASSERT_EQ(labeling->labels.size(), scan.output.cloud.size());
    auto instances = cloud::ReadIntField(scan.output.cloud, "instance");
    int on_kurt = 0, labeled = 0;
    for (size_t i = 0; i < labeling->labels.size(); ++i) {
      if (labeling->labels[i] != 1) continue;
      ++labeled;
      on_kurt += (*instances)[i] == kurt->instance;
    }
    labeled_scans += on_kurt > 50 && on_kurt > labeled / 2;
    trace += absl::StrCat(" seed ", seed, ": ", result->objects.size(), " detections, nearest ",
                          nearest, " m, ", on_kurt, " of ", labeled, " labeled points on it;");
  }
  EXPECT_GE(found, 1) << trace;
  EXPECT_GE(labeled_scans, 1) << trace;
}

TEST_F(CascadeKindTest, LoadsItsProtoAndRejectsInconsistentModels) {
  ASSERT_TRUE(LoadRuntime(*model_).ok());
  v1::Model other = *model_;
  other.mutable_bln();  // Another kind's params replace the oneof.
  EXPECT_EQ(LoadRuntime(other).status().message(),
            "cascade: a CASCADE model needs cascade parameters");
  v1::Model broken = *model_;
  broken.mutable_cascade()->mutable_classes(0)->set_reflectance_cascade("<opencv_storage>");
  auto status = LoadRuntime(broken).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(status.message(), "'kurt' reflectance_cascade")) << status;
  v1::Model label = *model_;
  label.mutable_cascade()->mutable_classes(0)->set_label(3);
  EXPECT_EQ(LoadRuntime(label).status().code(), absl::StatusCode::kInvalidArgument);
  v1::Model window = *model_;
  window.mutable_cascade()->mutable_classes(0)->set_width(24);  // Not the cascades' window.
  EXPECT_EQ(LoadRuntime(window).status().code(), absl::StatusCode::kInvalidArgument);
  v1::Model points = *model_;
  points.mutable_cascade()->mutable_classes(0)->mutable_points()->RemoveLast();
  EXPECT_EQ(LoadRuntime(points).status().code(), absl::StatusCode::kInvalidArgument);
  v1::Model version = *model_;
  version.mutable_cascade()->set_version(7);
  EXPECT_EQ(LoadRuntime(version).status().code(), absl::StatusCode::kInvalidArgument);
  v1::Model option = *model_;
  (*option.mutable_cascade()->mutable_options())["yaw_starts"] = "-3";
  EXPECT_EQ(LoadRuntime(option).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(CascadeKindTest, ScansWithoutInstancesOrReflectanceAreNamedErrors) {
  sim::Simulation scan = TestScan(3);
  auto raw = cloud::ReadIntField(scan.output.cloud, "label");
  std::vector<int32_t> labels;
  for (int32_t id : *raw) labels.push_back(id == 11 ? 1 : -1);
  cloud::LabeledCloud item{cloud::FromPoints(*cloud::ReadPoints(scan.output.cloud)), labels,
                           "scan.pcd"};
  auto trained = CascadeKind().Train({item}, SimClasses(), {{"classes", "kurt"}}, JobContext{});
  EXPECT_EQ(trained.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(trained.status().message(),
                                "scan.pcd: a CASCADE training scan "
                                "needs an 'instance' field"))
      << trained.status();
  trained = CascadeKind().Train({item}, SimClasses(), {{"classes", "sofa"}}, JobContext{});
  EXPECT_EQ(trained.status().code(), absl::StatusCode::kInvalidArgument);

  auto runtime = LoadRuntime(*model_);
  ASSERT_TRUE(runtime.ok());
  auto labeled = (*runtime)->Label(item.cloud, CancelToken());  // x y z only.
  EXPECT_EQ(labeled.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(labeled.status().message(), "reflectance")) << labeled.status();
}

}  // namespace
}  // namespace percept::server::kinds
