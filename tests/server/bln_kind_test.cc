// The BLN kind through the server's Kind interface on simulated TOF table
// settings: categories from the classes of instance points, or from the
// `categories` parameter (the simulator gives the table an instance id
// too); bad categories and clouds without instance ids are INVALID_ARGUMENT
// naming the problem; the loaded runtime categorizes a held-out view.
#include <gtest/gtest.h>

#include "core/cloud/io.h"
#include "core/sim/labels.h"
#include "core/sim/simulate.h"
#include "core/tabletop/categorizer.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

const std::vector<std::string> kObjects = {"box", "plate", "glass", "mug", "bottle", "silverware"};

cloud::LabelMap TabletopMap() {
  using namespace sim::labels::tabletop;
  return *cloud::LabelMap::FromClasses("sim_tabletop", {{"table", {kTable}},
                                                        {"box", {kBox}},
                                                        {"plate", {kPlate}},
                                                        {"glass", {kGlass}},
                                                        {"mug", {kMug}},
                                                        {"bottle", {kBottle}},
                                                        {"silverware", {kSilverware}}});
}

std::vector<cloud::LabeledCloud> Views(uint64_t first_seed, int count) {
  std::vector<cloud::LabeledCloud> views;
  for (int k = 0; k < count; ++k) {
    auto s = sim::Simulate({"tabletop", "tof", first_seed + k, {}});
    EXPECT_TRUE(s.ok()) << s.status();
    auto labeled = cloud::ApplyLabelMap(std::move(s->output.cloud), TabletopMap(), "sim");
    EXPECT_TRUE(labeled.ok()) << labeled.status();
    views.push_back(*std::move(labeled));
  }
  return views;
}

Parameters SimParameters() {
  return {{"up", "0,0,1"}, {"min_cluster_points", "20"}, {"min_component_points", "5"}};
}

std::vector<std::string> Classes(const v1::Model& model) {
  return {model.bln().classes().begin(), model.bln().classes().end()};
}

class BlnKindTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { train_ = new std::vector<cloud::LabeledCloud>(Views(1, 6)); }
  static void TearDownTestSuite() { delete train_; }
  const Kind& kind() { return **FindKind(v1::BLN, "kind"); }
  static std::vector<cloud::LabeledCloud>* train_;
};
std::vector<cloud::LabeledCloud>* BlnKindTest::train_ = nullptr;

TEST_F(BlnKindTest, CategoriesAreTheInstanceClassesOrTheListedOnes) {
  const auto names = TabletopMap().class_names();
  auto all = kind().Train(*train_, names, SimParameters(), {});
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_EQ(Classes(*all).front(), "table");  // The simulator's table is an instance.

  Parameters listed = SimParameters();
  listed["categories"] = "box,plate,glass,mug,bottle,silverware";
  auto objects = kind().Train(*train_, names, listed, {});
  ASSERT_TRUE(objects.ok()) << objects.status();
  std::vector<std::string> want = kObjects;
  want.push_back("ambiguous");
  EXPECT_EQ(Classes(*objects), want);
  EXPECT_EQ(objects->info().hyper_parameters().at("categories"), listed["categories"]);

  auto runtime = kind().Load(*objects);
  ASSERT_TRUE(runtime.ok()) << runtime.status();
  ASSERT_NE((*runtime)->categorizer(), nullptr);
  const auto test = Views(100001, 1);
  const tabletop::Categorizer& categorizer = *(*runtime)->categorizer();
  auto result = categorizer.Categorize(test[0].cloud, {});
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_GE(result->objects.size(), 3u);
  for (const auto& o : result->objects) {
    ASSERT_GE(o.category, 0);
    EXPECT_NE(categorizer.classes()[o.category], "table");
    double total = 0;
    for (double p : o.posterior) total += p;
    EXPECT_NEAR(total, 1.0, 1e-6);
  }
}

TEST_F(BlnKindTest, BadCategoriesAndMissingInstancesAreRejected) {
  const auto names = TabletopMap().class_names();
  Parameters bad = SimParameters();
  bad["categories"] = "box,spoon";
  EXPECT_EQ(kind().Train(*train_, names, bad, {}).status(),
            absl::InvalidArgumentError("categories: 'spoon' is not a class of the label map"));
  bad["categories"] = ",";
  EXPECT_EQ(kind().Train(*train_, names, bad, {}).status(),
            absl::InvalidArgumentError("categories: lists no class"));
  EXPECT_TRUE(kind().ValidateParameters({{"categories", "box"}}).ok());

  cloud::LabeledCloud no_instance;
  no_instance.cloud = cloud::FromPoints({{0, 0, 0}});
  no_instance.labels = {0};
  no_instance.source = "flat.pcd";
  EXPECT_EQ(kind().Train({no_instance}, names, SimParameters(), {}).status(),
            absl::InvalidArgumentError(
                "flat.pcd: a bln model needs an 'instance' field (per-point object ids)"));
}

}  // namespace
}  // namespace percept::server::kinds
