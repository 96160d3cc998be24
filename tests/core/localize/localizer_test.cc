// The localizer's matching steps on a simulated scan (core/sim localization
// family, fixed sizes): the model database's surface model of the Kurt
// robot against its ray-cast points.
#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "core/localize/localizer.h"
#include "core/sim/labels.h"
#include "core/sim/simulate.h"

namespace percept::localize {
namespace {

double Degrees(const Eigen::Matrix3d& r) {
  return Eigen::AngleAxisd(r).angle() * 180 / std::numbers::pi;
}

struct Fixture {
  sim::Simulation sim;
  cloud::Points points;
  std::vector<RenderedView> views;
  const sim::Object* kurt = nullptr;
  ClassModel model;
  TruthBox box;
  int view = -1;
};

void PrepareModel(ClassModel* m) {
  // As Prepare does, without the cascade checks.
  cloud::Points thinned;
  std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3d, int>> cells;
  for (const auto& p : m->points) {
    auto& c = cells
                  .try_emplace({static_cast<int>(std::floor(p.x() / 0.01)),
                                static_cast<int>(std::floor(p.y() / 0.01)),
                                static_cast<int>(std::floor(p.z() / 0.01))},
                               Eigen::Vector3d::Zero(), 0)
                  .first->second;
    c.first += p.cast<double>();
    ++c.second;
  }
  for (const auto& [key, c] : cells) thinned.push_back((c.first / c.second).cast<float>());
  m->points = thinned;
  m->radius = ModelRadius(m->points);
  m->normals = ModelNormals(m->points, 0.03);
  m->target = std::make_shared<const IcpTarget>(m->points, m->normals);
}

// Scan `seed` (default 3) of the localization family with fixed sizes, the
// Kurt's prepared model from its surfaces and its first valid truth box.
Fixture MakeFixture(uint64_t seed = 3) {
  Fixture f;
  auto sim = sim::Simulate({"localization", "laser", seed, {{"fixed_sizes", "1"}}});
  EXPECT_TRUE(sim.ok()) << sim.status();
  f.sim = std::move(*sim);
  const cloud::PointCloud& cloud = f.sim.output.cloud;
  f.points = *cloud::ReadPoints(cloud);
  f.views = *Render(cloud, RenderOptions{}, true);
  for (const sim::Object& o : f.sim.scene.objects)
    if (o.label == sim::labels::localization::kKurt) f.kurt = &o;
  EXPECT_NE(f.kurt, nullptr);
  f.model.object = DefaultClasses()[1];
  f.model.points = sim::SampleObjectSurface(f.sim.scene, f.kurt->instance, 0.005);
  // Prepare needs cascades; the matching needs only the prepared points.
  f.model.depth = f.model.reflectance = Cascade{};
  const auto labels = *cloud::ReadIntField(cloud, "label");
  const auto instances = *cloud::ReadIntField(cloud, "instance");
  std::vector<ObjectBox> boxes;
  for (const sim::Object& o : f.sim.scene.objects)
    boxes.push_back({o.instance, o.pose, o.box_center, o.box_size});
  for (size_t v = 0; v < f.views.size() && f.view < 0; ++v)
    for (const TruthBox& t : TruthBoxes(f.views[v], labels, instances, DefaultClasses(), boxes))
      if (t.instance == f.kurt->instance && t.valid) f.box = t, f.view = static_cast<int>(v);
  EXPECT_GE(f.view, 0);
  PrepareModel(&f.model);
  return f;
}

// LocalizeBox on the fixture's Kurt box; the test fails unless it localizes.
Localized LocalizeFixtureBox(const Fixture& f, const LocalizeOptions& o) {
  Localized l;
  l.box = f.box.box;
  LocalizeTimings timings;
  EXPECT_TRUE(LocalizeBox(f.model, f.points, f.views[f.view], o, {}, &l, &timings).ok());
  EXPECT_TRUE(l.localized);
  return l;
}

TEST(LocalizeBoxTest, LocalizesTheKurtWithinTwoCentimetresAndTwoDegrees) {
  Fixture f = MakeFixture();
  ASSERT_GE(f.view, 0);
  LocalizeOptions o;
  o.floor_height = 0;
  const Localized l = LocalizeFixtureBox(f, o);
  ASSERT_TRUE(l.localized);
  const Eigen::Isometry3d error = f.kurt->pose.inverse() * l.pose;
  EXPECT_LT(error.translation().norm(), 0.02);
  EXPECT_LT(Degrees(error.linear()), 2.0);
  EXPECT_LT(l.free_space, 0.05);
  EXPECT_GT(l.points, 100);
}

// Validation scan 2006: the nearest layer spanning the Kurt's box (view 1)
// is an occluder 1 m before it, whose best fit scores worse than
// retry_score; the box's next layer is the Kurt (104 of its 109 points),
// matched within 2 cm and 2 degrees.
TEST(LocalizeBoxTest, RetriesTheBoxsOtherLayersWhenTheFitIsPoor) {
  Fixture f = MakeFixture(2006);
  ASSERT_EQ(f.view, 1);
  LocalizeOptions o;
  o.floor_height = 0;
  o.retry_layers = 0;
  const Localized occluder = LocalizeFixtureBox(f, o);
  EXPECT_GT((f.kurt->pose.inverse() * occluder.pose).translation().norm(), 0.5);
  o.retry_layers = LocalizeOptions{}.retry_layers;
  const Localized l = LocalizeFixtureBox(f, o);
  const Eigen::Isometry3d error = f.kurt->pose.inverse() * l.pose;
  EXPECT_LT(error.translation().norm(), 0.02);
  EXPECT_LT(Degrees(error.linear()), 2.0);
  EXPECT_GT(l.points, 100);
  EXPECT_NE(l.points, occluder.points);
}

// Within 1 mm and 0.1 degree of each other.
void ExpectSamePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                    const std::string& what) {
  const Eigen::Isometry3d between = a.inverse() * b;
  EXPECT_LT(between.translation().norm(), 0.001) << what;
  EXPECT_LT(Degrees(between.linear()), 0.1) << what;
}

// The upright fits from the yaw starts on evenly strided subsets of the
// points (coarse_points: the default 300, and 200) end, after the
// refinement on all points, where the fits on all points (0) end (this Kurt).
TEST(LocalizeBoxTest, CoarseFitsOnAStridedSubsetEndAtTheSamePose) {
  Fixture f = MakeFixture();
  ASSERT_GE(f.view, 0);
  LocalizeOptions o;
  o.floor_height = 0;
  EXPECT_EQ(o.coarse_points, 300);
  std::vector<Localized> results;
  for (const int coarse_points : {0, 300, 200}) {
    o.coarse_points = coarse_points;
    results.push_back(LocalizeFixtureBox(f, o));
    ASSERT_TRUE(results.back().localized);
  }
  ASSERT_GT(results[0].points, 300);  // The subsets are real ones.
  ExpectSamePose(results[0].pose, results[1].pose, "coarse_points 300");
  ExpectSamePose(results[0].pose, results[2].pose, "coarse_points 200");
  EXPECT_EQ(results[0].points, results[1].points);
}

// Pruning the yaw starts after a few upright iterations (default: 4 of 8
// after 8 of 20; also 3 after 4) ends, on this Kurt, where all eight
// starts end.
TEST(LocalizeBoxTest, PrunedYawStartsEndAtTheSamePose) {
  Fixture f = MakeFixture();
  ASSERT_GE(f.view, 0);
  LocalizeOptions o;
  o.floor_height = 0;
  EXPECT_EQ(o.coarse_survivors, 4);
  EXPECT_EQ(o.coarse_prune_after, 8);
  LocalizeOptions unpruned = o;
  unpruned.coarse_survivors = o.yaw_starts;
  const Localized all = LocalizeFixtureBox(f, unpruned);
  for (const auto& [survivors, after] : {std::pair{4, 8}, std::pair{3, 4}}) {
    o.coarse_survivors = survivors;
    o.coarse_prune_after = after;
    const Localized pruned = LocalizeFixtureBox(f, o);
    ASSERT_TRUE(all.localized && pruned.localized);
    ExpectSamePose(all.pose, pruned.pose,
                   std::to_string(survivors) + " after " + std::to_string(after));
  }
}

// The Kurt's error (cm, degrees) in a localization.
std::pair<double, double> ErrorOf(const Fixture& f, const Localized& l) {
  const Eigen::Isometry3d e = f.kurt->pose.inverse() * l.pose;
  return {e.translation().norm() * 100, Degrees(e.linear())};
}

// Scan 4: one yaw start at heading 0, the Kurt turned by -72 degrees; the
// upright fits end a quarter turn off (89 degrees); the polish's turns (a
// quarter turn each way, a half turn) reach the truth. On scan 3 (the Kurt
// 10 degrees from the start) the fit is right and the turns keep it.
TEST(LocalizeBoxTest, PolishTurnsRecoverAFitAQuarterTurnOff) {
  for (const uint64_t seed : {4, 3}) {
    Fixture f = MakeFixture(seed);
    ASSERT_GE(f.view, 0);
    LocalizeOptions o;
    o.floor_height = 0;
    EXPECT_EQ(o.polish_turns, 3);
    o.yaw_starts = o.refined_starts = o.coarse_survivors = 1;
    o.polish_shift = 0;
    o.polish_turns = 0;
    const auto [t0, r0] = ErrorOf(f, LocalizeFixtureBox(f, o));
    o.polish_turns = 3;
    const auto [t1, r1] = ErrorOf(f, LocalizeFixtureBox(f, o));
    if (seed == 4) {
      EXPECT_GT(r0, 80);
    } else {
      EXPECT_LT(r0, 2) << "seed " << seed;
    }
    EXPECT_LT(t1, 1) << "seed " << seed;
    EXPECT_LT(r1, 2) << "seed " << seed;
  }
}

// Scan 10: with a fine ICP that starts at its 2 cm floor and two upright
// iterations per start (one layer), the fit stops 8 degrees off; shifting
// it by 3 cm along the Kurt's axes and refining, up to four rounds, walks
// it to within 1 cm and 2 degrees.
TEST(LocalizeBoxTest, PolishShiftsWalkAShortRangeFitToTheTruth) {
  Fixture f = MakeFixture(10);
  ASSERT_GE(f.view, 0);
  LocalizeOptions o;
  o.floor_height = 0;
  o.retry_layers = 0;
  o.polish_turns = 0;
  o.fine.max_distance = o.fine.min_distance;
  o.coarse.iterations = 2;
  o.polish_shift = 0.03;
  o.polish_rounds = 0;
  const auto [t0, r0] = ErrorOf(f, LocalizeFixtureBox(f, o));
  EXPECT_GT(r0, 5);
  o.polish_rounds = 4;
  const auto [t1, r1] = ErrorOf(f, LocalizeFixtureBox(f, o));
  EXPECT_LT(t1, 1);
  EXPECT_LT(r1, 2);
}

TEST(LocalizeOptionsTest, NamesBadThreadsAndCoarsePoints) {
  LocalizeOptions o;
  o.threads = 0;
  EXPECT_EQ(o.Validate().message(), "localize threads must be in [1, 64]");
  o.threads = 2;
  o.coarse_points = -1;
  EXPECT_EQ(o.Validate().message(), "localize coarse_points must be >= 0");
  o.coarse_points = 0;
  o.coarse_survivors = 0;
  EXPECT_EQ(o.Validate().message(), "localize coarse_survivors must be >= 1");
  o.coarse_survivors = 4;
  o.coarse_prune_after = 0;
  EXPECT_EQ(o.Validate().message(), "localize coarse_prune_after must be >= 1");
  o.coarse_prune_after = 6;
  o.polish_turns = 12;
  EXPECT_EQ(o.Validate().message(), "localize polish_turns must be in [0, 11]");
  o.polish_turns = 3;
  o.polish_shift = -0.01;
  EXPECT_EQ(o.Validate().message(), "localize polish_shift must be >= 0");
  o.polish_shift = 0.03;
  o.polish_rounds = 9;
  EXPECT_EQ(o.Validate().message(), "localize polish_rounds must be in [0, 8]");
  o.polish_rounds = 2;
  o.polish_iterations = -1;
  EXPECT_EQ(o.Validate().message(), "localize polish_iterations must be in [0, 10000]");
  o.polish_iterations = 20;
  for (const double share : {-0.1, 1.5}) {
    o.same_object_share = share;
    EXPECT_EQ(o.Validate().message(), "localize same_object_share must be in [0, 1]");
  }
  o.same_object_share = 0.5;
  EXPECT_TRUE(o.Validate().ok());
}

TEST(LocalizeBoxTest, FineIcpFromAPerturbedPoseRecoversTheTruth) {
  Fixture f = MakeFixture();
  ASSERT_GE(f.view, 0);
  cloud::Points data;
  for (const auto& p : f.points)
    if (p.allFinite() && p.z() > 0.03 && f.kurt->Contains(p.cast<double>(), 0.05))
      data.push_back(p);
  ASSERT_GT(data.size(), 200u);
  // 10 cm and 10 degrees off; the data -> model ICP as LocalizeBox runs it.
  Eigen::Isometry3d perturbed = f.kurt->pose;
  perturbed.translation() += Eigen::Vector3d(0.06, -0.08, 0.0);
  perturbed.linear() =
      perturbed.linear() * Eigen::AngleAxisd(0.1745, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const LocalizeOptions o;
  IcpOptions fine = o.fine;
  fine.max_distance = 0.2;
  fine.iterations = 80;
  for (bool plane : {false, true}) {
    fine.point_to_plane = plane;
    auto r = Icp(data, *f.model.target, perturbed.inverse(), fine);
    ASSERT_TRUE(r.ok()) << r.status();
    const Eigen::Isometry3d error = f.kurt->pose.inverse() * r->pose.inverse();
    EXPECT_LT(error.translation().norm(), 0.01) << "point_to_plane " << plane;
    EXPECT_LT(Degrees(error.linear()), 1.0) << "point_to_plane " << plane;
  }
}

TEST(LocalizeVerifyTest, KeepsOnlyPlausibleMatchesOnceThresholdsAreSet) {
  LocalizeOptions o;
  Localized good, poor_fit, seen_through, not_localized;
  good.localized = poor_fit.localized = seen_through.localized = true;
  good.fitness = 0.9, good.free_space = 0.1;
  poor_fit.fitness = 0.3, poor_fit.free_space = 0.1;
  seen_through.fitness = 0.9, seen_through.free_space = 0.7;
  // Defaults (0 and 1): every detection stays, localized or not.
  for (const Localized* l : {&good, &poor_fit, &seen_through, &not_localized})
    EXPECT_TRUE(Verified(*l, o));
  o.verify_min_fitness = 0.5;
  o.verify_max_free_space = 0.5;
  EXPECT_TRUE(Verified(good, o));
  EXPECT_FALSE(Verified(poor_fit, o));
  EXPECT_FALSE(Verified(seen_through, o));
  EXPECT_FALSE(Verified(not_localized, o));
  good.fitness = 0.5, good.free_space = 0.5;  // The bounds themselves pass.
  EXPECT_TRUE(Verified(good, o));
}

TEST(LocalizeFreeSpaceTest, AModelBeforeTheMeasuredSurfaceViolatesFreeSpace) {
  Fixture f = MakeFixture();
  ASSERT_GE(f.view, 0);
  const RenderedView& view = f.views[f.view];
  const FreeSpace at_truth =
      FreeSpaceCheck(f.model.points, f.kurt->pose, view, 0.05, 2, f.model.normals);
  EXPECT_GT(at_truth.supported, 50);
  EXPECT_LT(at_truth.share(), 0.05);
  // 40 cm towards the laser: the laser saw the Kurt (and the floor) behind it.
  Eigen::Isometry3d nearer = f.kurt->pose;
  Eigen::Vector3d towards = view.world_from_camera.translation() - nearer.translation();
  towards.z() = 0;
  nearer.translation() += 0.4 * towards.normalized();
  const FreeSpace before = FreeSpaceCheck(f.model.points, nearer, view, 0.05, 2, f.model.normals);
  EXPECT_GT(before.share(), 0.5);
  // Unweighted counts every point alike.
  const FreeSpace plain = FreeSpaceCheck(f.model.points, f.kurt->pose, view, 0.05, 2);
  EXPECT_GE(plain.supported + plain.violating, at_truth.supported + at_truth.violating);
}

TEST(LocalizeSameObjectTest, DetectionsSharingMostOfTheirPointsTakeTheLargestOnesMatch) {
  const auto detection = [](int32_t label) {
    Localized l;
    l.label = label;
    return l;
  };
  const auto range = [](int from, int to) {
    std::vector<int> v;
    for (int i = from; i < to; ++i) v.push_back(i);
    return v;
  };
  // 0: a chair cut by its view's border (50 of 2's points); 1: another
  // chair beside it (25 of its 100 points shared with 2); 2: the whole
  // chair in the next view; 3: a Kurt on 2's points; 4: no points.
  const std::vector<Localized> found = {detection(1), detection(1), detection(1), detection(2),
                                        detection(1)};
  const std::vector<std::vector<int>> layers = {
      range(50, 100), range(95, 195), range(0, 120), range(0, 120), {}};
  EXPECT_EQ(MatchedWith(found, layers, 0.5), (std::vector<size_t>{2, 1, 2, 3, 4}));
  EXPECT_EQ(MatchedWith(found, layers, 0.3), (std::vector<size_t>{2, 1, 2, 3, 4}));
  EXPECT_EQ(MatchedWith(found, layers, 0.25), (std::vector<size_t>{2, 2, 2, 3, 4}));
  EXPECT_EQ(MatchedWith(found, layers, 0), (std::vector<size_t>{0, 1, 2, 3, 4}));
}

}  // namespace
}  // namespace percept::localize
