#include "core/sim/scenes.h"

#include <filesystem>
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "core/cloud/io.h"
#include "core/sim/labels.h"
#include "core/sim/simulate.h"
#include "tests/core/sim/sim_test_util.h"

namespace percept::sim {
namespace {

Simulation Simulated(const std::string& family, const std::string& sensor, uint64_t seed,
                     std::vector<std::pair<std::string, std::string>> params = {}) {
  auto sim = Simulate({family, sensor, seed, std::move(params)});
  EXPECT_TRUE(sim.ok()) << sim.status();
  return std::move(*sim);
}

// Points of each instance (artefact-free returns only).
std::map<int32_t, std::vector<Eigen::Vector3d>> PointsByInstance(const SensorOutput& out) {
  const cloud::Points p = testing::Xyz(out.cloud);
  const std::vector<int32_t> instance = testing::Ints(out.cloud, "instance");
  const std::vector<int32_t> artifact = testing::Ints(out.cloud, "artifact");
  std::map<int32_t, std::vector<Eigen::Vector3d>> by;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].allFinite() && artifact[i] == 0 && instance[i] != 0)
      by[instance[i]].push_back(p[i].cast<double>());
  }
  return by;
}

// How far noise can carry a point off its surface: three sigmas plus, for
// the Kinect, a disparity step (sensor defaults).
double Margin(const std::string& sensor, double range) {
  if (sensor == "laser") return 0.04;
  if (sensor == "tof") return 0.06;
  const double z2 = range * range;
  return 0.02 + 3 * 1.425e-3 * z2 + z2 / (525 * 0.075 * 8);
}

TEST(ScenesTest, EveryFamilyWithEverySensorItIsMeantForIsDeterministicPerSeed) {
  for (const std::string& family : SceneFamilies()) {
    for (const std::string& sensor : FamilySensors(family)) {
      const Simulation a = Simulated(family, sensor, 7), b = Simulated(family, sensor, 7),
                       c = Simulated(family, sensor, 8);
      EXPECT_EQ(a.output.cloud.data, b.output.cloud.data) << family << " " << sensor;
      EXPECT_EQ(GroundTruthJson(a.scene, a.output, 7), GroundTruthJson(b.scene, b.output, 7));
      EXPECT_NE(a.output.cloud.data, c.output.cloud.data) << family << " " << sensor;
      EXPECT_FALSE(a.scene.objects.empty()) << family;
      // Every class the cloud shows is a class of the family.
      for (int32_t l : testing::Ints(a.output.cloud, "label")) {
        ASSERT_TRUE(l == 0 || a.scene.classes.count(l)) << family << " label " << l;
      }
    }
  }
}

TEST(ScenesTest, EveryWindowPointLiesInsideItsWindowsBox) {
  for (uint64_t seed : {1, 2, 3}) {
    const Simulation sim = Simulated("facade", "laser", seed, {{"angular_step_deg", "0.25"}});
    const cloud::Points p = testing::Xyz(sim.output.cloud);
    const std::vector<int32_t> label = testing::Ints(sim.output.cloud, "label");
    const std::vector<int32_t> instance = testing::Ints(sim.output.cloud, "instance");
    const std::vector<int32_t> artifact = testing::Ints(sim.output.cloud, "artifact");
    int windows = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      if (label[i] != labels::facade::kWindow ||
          artifact[i] == static_cast<int32_t>(Artifact::kMixedPixel))
        continue;
      const Object* o = sim.scene.FindObject(instance[i]);
      ASSERT_NE(o, nullptr);
      EXPECT_EQ(o->label, labels::facade::kWindow);
      ASSERT_TRUE(o->Contains(p[i].cast<double>(), 0.05)) << "seed " << seed << " point " << i;
      ++windows;
    }
    EXPECT_GT(windows, 500) << seed;
    std::set<std::string> kinds;
    for (const Object& o : sim.scene.objects) {
      if (o.label == labels::facade::kWindow) kinds.insert(o.kind);
    }
    EXPECT_GE(kinds.size(), 2u) << seed;
    EXPECT_TRUE(kinds.count("roof")) << seed;
  }
}

TEST(ScenesTest, ObjectPosesAndBoxesReprojectOntoTheirPoints) {
  for (const auto& [family, sensor] :
       {std::pair{"tabletop", "kinect"}, std::pair{"tabletop", "tof"},
        std::pair{"localization", "laser"}, std::pair{"room", "kinect"}}) {
    const Simulation sim = Simulated(family, sensor, 3);
    int checked = 0;
    for (const auto& [instance, points] : PointsByInstance(sim.output)) {
      const Object* o = sim.scene.FindObject(instance);
      ASSERT_NE(o, nullptr) << family;
      int inside = 0;
      const Eigen::Vector3d eye = sim.output.pose.translation();
      for (const Eigen::Vector3d& p : points)
        inside += o->Contains(p, Margin(sensor, (p - eye).norm()));
      EXPECT_GE(inside, 0.97 * points.size()) << family << " " << sensor << " " << o->name;
      ++checked;
      if (sensor == std::string("laser")) continue;
      // The box projected into the camera covers the pixels of the points.
      const CameraModel& camera = sim.output.cameras[0];
      Eigen::AlignedBox2d projected, seen;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner(c & 1 ? 0.5 : -0.5, c & 2 ? 0.5 : -0.5, c & 4 ? 0.5 : -0.5);
        Eigen::Vector2d px;
        double depth;
        if (camera.Project(o->pose * (o->box_center + corner.cwiseProduct(o->box_size)), &px,
                           &depth))
          projected.extend(px);
      }
      for (const Eigen::Vector3d& p : points) {
        Eigen::Vector2d px;
        double depth;
        if (camera.Project(p, &px, &depth)) seen.extend(px);
      }
      projected.extend(projected.min() - Eigen::Vector2d(3, 3))
          .extend(projected.max() + Eigen::Vector2d(3, 3));
      EXPECT_TRUE(projected.contains(seen)) << family << " " << o->name;
    }
    EXPECT_GT(checked, 2) << family << " " << sensor;
  }
}

TEST(ScenesTest, KitchenFixturesAndHingesBelongToFrontsAndMatchThePoints) {
  const Simulation sim =
      Simulated("kitchen", "laser", 4, {{"angular_step_deg", "0.25"}, {"pitch_step_deg", "0.25"}});
  ASSERT_FALSE(sim.scene.fixtures.empty());
  ASSERT_FALSE(sim.scene.hinges.empty());
  const auto by = PointsByInstance(sim.output);
  int handles_seen = 0;
  for (const Fixture& f : sim.scene.fixtures) {
    ASSERT_NE(sim.scene.FindObject(f.parent), nullptr);
    const auto it = by.find(f.instance);
    if (it == by.end()) continue;
    for (const Eigen::Vector3d& p : it->second)
      ASSERT_LT((p - f.position).norm(), f.length / 2 + 0.06);
    handles_seen += f.kind == Fixture::Kind::kHandle;
  }
  EXPECT_GT(handles_seen, 3);
  for (const Hinge& h : sim.scene.hinges) {
    const Object* door = sim.scene.FindObject(h.door);
    ASSERT_NE(door, nullptr);
    EXPECT_TRUE(door->label == labels::kitchen::kCupboard ||
                door->label == labels::kitchen::kFridge || door->label == labels::kitchen::kOven ||
                door->label == labels::kitchen::kDishwasher);
    EXPECT_TRUE(door->Contains(h.point, 0.02)) << h.side;  // The axis runs along the front's edge.
    EXPECT_NEAR(h.axis.norm(), 1, 1e-9);
  }
}

TEST(ScenesTest, ThermalShowsHotAndColdContentsAgainstRoomTemperature) {
  int hot = 0, cold = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const Simulation sim = Simulated("tabletop", "tof", seed,
                                     {{"hot_probability", "0.5"}, {"cold_probability", "0.5"}});
    const std::vector<double> t = testing::Floats(sim.output.cloud, "temperature");
    const std::vector<int32_t> instance = testing::Ints(sim.output.cloud, "instance");
    std::map<int32_t, std::vector<double>> by;
    for (size_t i = 0; i < t.size(); ++i) {
      if (instance[i] && !std::isnan(t[i])) by[instance[i]].push_back(t[i]);
    }
    for (const auto& [id, temps] : by) {
      const Object* o = sim.scene.FindObject(id);
      if (temps.size() < 30 || (o->kind != "hot" && o->kind != "cold")) continue;
      const double mean = testing::Mean(temps);
      if (o->kind == "hot") hot += mean > sim.scene.ambient_temperature + 8;
      if (o->kind == "cold") cold += mean < sim.scene.ambient_temperature - 3;
    }
  }
  EXPECT_GT(hot, 1);
  EXPECT_GT(cold, 1);
}

TEST(ScenesTest, BadRequestsNameTheProblem) {
  auto unknown = Simulate({"castle", "", 1, {}});
  EXPECT_TRUE(absl::IsNotFound(unknown.status()));
  auto sensor = Simulate({"facade", "sonar", 1, {}});
  EXPECT_TRUE(absl::IsNotFound(sensor.status()));
  auto param = Simulate({"facade", "laser", 1, {{"colour", "red"}}});
  EXPECT_TRUE(absl::IsInvalidArgument(param.status()));
  EXPECT_NE(param.status().message().find("range_sigma"), std::string::npos);
  EXPECT_NE(param.status().message().find("window_kinds"), std::string::npos);
  auto value = Simulate({"facade", "laser", 1, {{"floors", "0"}}});
  EXPECT_TRUE(absl::IsInvalidArgument(value.status()));
  EXPECT_NE(value.status().message().find("floors"), std::string::npos);
  auto bad_sensor = Simulate({"room", "kinect", 1, {{"baseline", "-1"}}});
  EXPECT_NE(bad_sensor.status().message().find("baseline"), std::string::npos);
}

TEST(ScenesTest, CaptureFolderHoldsCloudImagesAndGroundTruth) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / "percept_sim_capture_test").string();
  std::filesystem::remove_all(dir);
  const Simulation sim = Simulated("tabletop", "tof", 2);
  ASSERT_TRUE(WriteCapture(sim, 2, dir).ok());
  auto cloud = cloud::ReadCloud(dir + "/cloud.pcd");
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  EXPECT_EQ(cloud->width, 176u);
  EXPECT_EQ(cloud->height, 144u);
  EXPECT_EQ(testing::Ints(*cloud, "instance"), testing::Ints(sim.output.cloud, "instance"));
  for (const char* image : {"depth", "amplitude", "confidence", "rgb", "thermal"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + image + ".png")) << image;
  }
  nlohmann::json gt;
  std::ifstream(dir + "/ground_truth.json") >> gt;
  EXPECT_EQ(gt["family"], "tabletop");
  EXPECT_EQ(gt["objects"].size(), sim.scene.objects.size());
  EXPECT_EQ(gt["calibration"]["cameras"].size(), 3u);
  EXPECT_EQ(gt["classes"]["12"], "glass");
  EXPECT_EQ(gt["objects"][0]["pose"]["quaternion"].size(), 4u);
  std::filesystem::remove_all(dir);
}

}  // namespace
TEST(ScenesTest, LocalizationFixedSizesKeepsTheLayoutAndMakesChairsAlike) {
  const Simulation random = Simulated("localization", "laser", 5);
  const Simulation fixed = Simulated("localization", "laser", 5, {{"fixed_sizes", "1"}});
  ASSERT_EQ(random.scene.objects.size(), fixed.scene.objects.size());
  std::vector<Eigen::Vector3d> chair_boxes;
  for (size_t i = 0; i < fixed.scene.objects.size(); ++i) {
    const Object& a = random.scene.objects[i];
    const Object& b = fixed.scene.objects[i];
    EXPECT_EQ(a.label, b.label);
    EXPECT_LT((a.pose.translation() - b.pose.translation()).norm(), 1e-12);
    EXPECT_LT((a.pose.linear() - b.pose.linear()).norm(), 1e-12);
    if (b.label == labels::localization::kChair) chair_boxes.push_back(b.box_size);
    if (b.label == labels::localization::kPerson) {
      EXPECT_NEAR(b.box_size.z(), 1.78, 1e-9);
    }
  }
  ASSERT_EQ(chair_boxes.size(), 3u);
  for (const Eigen::Vector3d& size : chair_boxes) {
    EXPECT_NEAR(size.x(), 0.47, 1e-9);
    EXPECT_NEAR(size.z(), 0.895, 1e-9);
  }
}

TEST(ScenesTest, SampleObjectSurfaceCoversTheObjectInItsFrame) {
  const Simulation sim = Simulated("localization", "laser", 5, {{"fixed_sizes", "1"}});
  for (const Object& o : sim.scene.objects) {
    if (o.label != labels::localization::kKurt) continue;
    const std::vector<Eigen::Vector3f> points = SampleObjectSurface(sim.scene, o.instance, 0.01);
    double area = 0;
    for (const Scene::MeshGeometry& m : sim.scene.meshes())
      if (m.surface.instance == o.instance) area += m.mesh.Area();
    // About area / spacing^2 points, every one inside the object's box.
    EXPECT_NEAR(static_cast<double>(points.size()), area / 1e-4, 0.03 * area / 1e-4);
    for (const Eigen::Vector3f& p : points)
      EXPECT_LE(((p.cast<double>() - o.box_center).cwiseAbs() - o.box_size / 2).maxCoeff(), 1e-3);
  }
  EXPECT_TRUE(SampleObjectSurface(sim.scene, 9999, 0.01).empty());
}

}  // namespace percept::sim
