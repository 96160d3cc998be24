// core/completion on synthetic window niches: two kinds of open boxes in a
// wall, some cut away as an occluder would, completed by their prototypes.
#include "core/completion/completion.h"

#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/completion/entities.h"
#include "core/completion/mesh.h"
#include "core/completion/shape.h"
#include "core/eval/surface_distance.h"

namespace percept::completion {
namespace {

constexpr int32_t kWall = 0, kWindow = 1;

struct Niche {
  float x, z, width;  // Opening centre on the wall (y = 0) and width; 1.4 m high, 0.5 m deep.
  float cut = 0;      // Share of the width removed on the right (an occluder).
};

// Points every `step` metres on the back and the four reveals of a niche;
// a double niche (width > 1.5) has a mullion bar in the middle.
cloud::Points NichePoints(const Niche& n, float step, bool full) {
  const float h = 1.4f, depth = 0.5f, w = n.width;
  cloud::Points out;
  const auto keep = [&](const Eigen::Vector3f& p) {
    if (full || n.cut == 0 || p.x() < n.x + w / 2 - n.cut * w) out.push_back(p);
  };
  for (float u = -w / 2; u <= w / 2; u += step) {
    for (float v = -h / 2; v <= h / 2; v += step) keep({n.x + u, depth, n.z + v});
    for (float d = 0; d < depth; d += step) {
      keep({n.x + u, d, n.z - h / 2});
      keep({n.x + u, d, n.z + h / 2});
    }
  }
  for (float v = -h / 2; v <= h / 2; v += step) {
    for (float d = 0; d < depth; d += step) {
      keep({n.x - w / 2, d, n.z + v});
      keep({n.x + w / 2, d, n.z + v});
    }
  }
  if (w > 1.5f) {
    for (float v = -h / 2; v <= h / 2; v += step) {
      for (float d = 0.25f; d < depth; d += step) keep({n.x, d, n.z + v});
    }
  }
  return out;
}

struct Scene {
  cloud::Points points;
  std::vector<int32_t> labels;
  std::vector<Niche> niches;
  std::vector<int> kind;  // Per niche: 0 single, 1 double.
};

Scene MakeScene() {
  Scene s;
  s.niches = {{-6, 1.5, 1.0}, {-3.5, 1.5, 1.0, 0.4}, {-1, 1.5, 1.0}, {1.5, 1.5, 1.0},
              {-5, 4.5, 1.8}, {-1.5, 4.5, 1.8, 0.3}, {2.0, 4.5, 1.8}};
  std::mt19937 random(3);
  std::normal_distribution<float> noise(0, 0.003f);
  for (const Niche& n : s.niches) {
    s.kind.push_back(n.width > 1.5f ? 1 : 0);
    for (auto p : NichePoints(n, 0.02f, false)) {
      s.points.push_back(p + Eigen::Vector3f(noise(random), noise(random), noise(random)));
      s.labels.push_back(kWindow);
    }
  }
  for (float x = -8; x <= 4; x += 0.05f) {
    for (float z = 0; z <= 6; z += 0.05f) {
      const bool in_hole = std::any_of(s.niches.begin(), s.niches.end(), [&](const Niche& n) {
        return std::abs(x - n.x) < n.width / 2 + 0.03f && std::abs(z - n.z) < 0.73f;
      });
      if (in_hole) continue;
      s.points.emplace_back(x, -0.01f, z);
      s.labels.push_back(kWall);
    }
  }
  return s;
}

// The niche an entity belongs to: the one whose opening holds its centroid.
int NicheOf(const Scene& s, const Entity& e) {
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (uint32_t i : e.indices) c += s.points[i];
  c /= static_cast<float>(e.indices.size());
  for (size_t k = 0; k < s.niches.size(); ++k) {
    if (std::abs(c.x() - s.niches[k].x) < s.niches[k].width / 2 &&
        std::abs(c.z() - s.niches[k].z) < 0.7f) {
      return static_cast<int>(k);
    }
  }
  return -1;
}

TEST(Complete, CutNichesAreCompletedByTheirKindsPrototype) {
  const Scene s = MakeScene();
  auto result = Complete(s.points, s.labels, {kWall, kWindow}, Options());
  ASSERT_TRUE(result.ok()) << result.status();

  std::vector<const Entity*> windows;
  for (const auto& e : result->entities) {
    if (e.label == kWindow) windows.push_back(&e);
  }
  ASSERT_EQ(windows.size(), s.niches.size());
  std::map<int, int> subclass_of_kind;
  for (const Entity* e : windows) {
    const int niche = NicheOf(s, *e);
    ASSERT_GE(niche, 0);
    const auto [it, added] = subclass_of_kind.emplace(s.kind[niche], e->subclass);
    EXPECT_EQ(it->second, e->subclass) << "niche " << niche << " left its kind's sub-class";
  }
  EXPECT_EQ(subclass_of_kind.size(), 2u);
  EXPECT_NE(subclass_of_kind[0], subclass_of_kind[1]);

  for (const Entity* e : windows) {
    const Niche& n = s.niches[NicheOf(s, *e)];
    const cloud::Points truth = NichePoints(n, 0.01f, true);  // The true surface, densely.
    const cloud::Points mesh = result->meshes[e->id].Sample(10000);
    ASSERT_FALSE(mesh.empty());
    EXPECT_GE(eval::ShareWithin(truth, mesh, 0.03f), 0.95)
        << "niche at x " << n.x << " cut " << n.cut;
    EXPECT_GE(eval::ShareWithin(mesh, truth, 0.03f), 0.95)
        << "niche at x " << n.x << " cut " << n.cut;
    if (n.cut > 0) {
      EXPECT_LT(eval::ShareWithin(truth, NichePoints(n, 0.01f, false), 0.03f),
                0.8);  // Was incomplete.
    }
  }
}

// Veil points: with a viewpoint, the points of a sheet along the rays
// (mixed pixels) are left out of the prototype, the niches' own points stay.
TEST(Complete, VeilPointsStayOutOfThePrototypes) {
  Scene s = MakeScene();
  const size_t niche_points = s.points.size();
  const Eigen::Vector3f eye(-2, -8, -4);
  // A sheet along the rays into each single niche's opening, from the
  // opening to the back (so it joins the niche's entity).
  for (const Niche& n : s.niches) {
    if (n.width > 1.5f) continue;
    for (float v = -0.6f; v <= 0.6f; v += 0.03f) {
      const Eigen::Vector3f entry(n.x - 0.2f, 0, n.z + v);
      const Eigen::Vector3f ray = (entry - eye).normalized();
      for (float t = 0.0f; t <= 0.49f; t += 0.02f) {
        s.points.push_back(entry + t / ray.y() * ray);
        s.labels.push_back(kWindow);
      }
    }
  }
  Options with_view;
  with_view.viewpoint = eye;
  for (const bool view : {false, true}) {
    auto result = Complete(s.points, s.labels, {kWindow}, view ? with_view : Options());
    ASSERT_TRUE(result.ok()) << result.status();
    // Completed points farther than 3 cm from every niche surface.
    cloud::Points truth;
    for (const Niche& n : s.niches) {
      for (const auto& p : NichePoints(n, 0.01f, true)) truth.push_back(p);
    }
    cloud::Points completed;
    for (size_t i = 0; i < result->points.size(); ++i) {
      if (result->entity[i] >= 0) completed.push_back(result->points[i]);
    }
    const double stray = 1 - eval::ShareWithin(completed, truth, 0.03f);
    if (view) {
      EXPECT_LT(stray, 0.01) << "veil points left in the prototypes";
    } else {
      EXPECT_GT(stray, 0.02) << "the sheet should show without a viewpoint";
    }
  }
  EXPECT_GT(s.points.size(), niche_points);
}

// Visibility of joins: a single niche fits one half of a double one (its
// back, top, bottom and one reveal lie on the double's), so it joins the
// doubles' sub-class by matching alone; placed there, the wall beside it
// lands in the double's opening, where the beams from the viewpoint went
// on to the back, and the check keeps it out.
TEST(Complete, ASingleNicheDoesNotJoinDoublesWhereItsWallWouldBlockTheirOpening) {
  Scene s;
  s.niches = {{-5, 1.5, 1.8}, {-2.5, 1.5, 1.8}, {0, 1.5, 1.8}, {2.5, 1.5, 1.0}};
  for (const Niche& n : s.niches) {
    for (const auto& p : NichePoints(n, 0.02f, false)) {
      s.points.push_back(p);
      s.labels.push_back(kWindow);
    }
  }
  for (float x = -6.5f; x <= 4; x += 0.05f) {
    for (float z = 0; z <= 3; z += 0.05f) {
      const bool in_hole = std::any_of(s.niches.begin(), s.niches.end(), [&](const Niche& n) {
        return std::abs(x - n.x) < n.width / 2 + 0.03f && std::abs(z - n.z) < 0.73f;
      });
      if (in_hole) continue;
      s.points.emplace_back(x, -0.01f, z);
      s.labels.push_back(kWall);
    }
  }
  Options options;
  options.viewpoint = Eigen::Vector3f(-1, -8, 1.5);
  for (const double max_free : {1.0, 0.1}) {
    options.max_context_free = max_free;
    auto result = Complete(s.points, s.labels, {kWindow}, options);
    ASSERT_TRUE(result.ok()) << result.status();
    ASSERT_EQ(result->entities.size(), 4u);
    std::vector<int> subclass(4, -1);
    for (const Entity& e : result->entities) subclass[NicheOf(s, e)] = e.subclass;
    EXPECT_EQ(subclass[0], subclass[1]);
    EXPECT_EQ(subclass[0], subclass[2]);
    if (max_free < 1) {
      EXPECT_NE(subclass[3], subclass[0]) << "the single joined the doubles";
    } else {
      EXPECT_EQ(subclass[3], subclass[0]) << "without the check the single fits a double";
    }
  }
}

TEST(Complete, AClassOfOneEntityKeepsItsOwnShape) {
  const Scene s = MakeScene();
  auto result = Complete(s.points, s.labels, {kWall}, Options());
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->entities.size(), 1u);
  const Entity& wall = result->entities[0];
  EXPECT_TRUE(wall.prototype_to_entity.isApprox(Eigen::Isometry3f::Identity()));
  ASSERT_EQ(result->prototypes.size(), 1u);
  EXPECT_EQ(result->prototypes[0].entities, std::vector<int>{0});
  const size_t wall_points = std::count(s.labels.begin(), s.labels.end(), kWall);
  EXPECT_EQ(wall.indices.size(), wall_points);
  EXPECT_EQ(result->prototypes[0].points.size(), wall_points);  // 5 cm spacing, 1 cm voxels.
  // The window points are kept as they were.
  EXPECT_EQ(std::count(result->entity.begin(), result->entity.end(), -1),
            static_cast<long>(s.points.size() - wall_points));
}

TEST(Complete, RejectsBadInputWithClearErrors) {
  const Scene s = MakeScene();
  auto mismatched = Complete(s.points, {kWall, kWall}, {kWall}, Options());
  EXPECT_EQ(mismatched.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(mismatched.status().message(), ::testing::HasSubstr("labels"));
  auto none = Complete(s.points, s.labels, {}, Options());
  EXPECT_THAT(none.status().message(), ::testing::HasSubstr("classes"));
  auto empty = Complete({}, {}, {kWindow}, Options());
  ASSERT_TRUE(empty.ok()) << empty.status();
  EXPECT_TRUE(empty->entities.empty());

  EXPECT_THAT(Options::FromParameters({{"tolerance", "-1"}}).status().message(),
              ::testing::HasSubstr("tolerance"));
  EXPECT_THAT(Options::FromParameters({{"iso_fraction", "x"}}).status().message(),
              ::testing::HasSubstr("iso_fraction"));
  EXPECT_THAT(Options::FromParameters({{"nosuch", "1"}}).status().message(),
              ::testing::HasSubstr("nosuch"));
  for (const char* key :
       {"veil_angle", "fine_rotation", "passes", "prototype_support", "support_radius",
        "fine_distance", "mixed_pixel_tolerance", "mixed_pixel_beams", "refit_share",
        "rotation_prior", "context_ring", "max_context_free"}) {
    EXPECT_THAT(Options::FromParameters({{key, "-1"}}).status().message(),
                ::testing::HasSubstr(key));
  }
  EXPECT_FALSE(Options::FromParameters({{"veil_angle", "91"}}).ok());
  EXPECT_FALSE(Options::FromParameters({{"fine_rotation", "2"}}).ok());
  EXPECT_FALSE(Options::FromParameters({{"refit_share", "1.5"}}).ok());
  EXPECT_FALSE(Options::FromParameters({{"mixed_pixel_beams", "0"}}).ok());
  EXPECT_FALSE(Options::FromParameters({{"max_context_free", "1.5"}}).ok());
  EXPECT_FALSE(Options::FromParameters({{"context_ring", "0"}}).ok());
  auto parsed = Options::FromParameters({{"min_points", "12"},
                                         {"mesh_cell", "0.03"},
                                         {"refit_share", "0.6"},
                                         {"rotation_prior", "0"},
                                         {"mixed_pixel_tolerance", "0.02"},
                                         {"mixed_pixel_beams", "2"},
                                         {"context_ring", "0.5"},
                                         {"max_context_free", "0.2"}});
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(parsed->min_points, 12);
  EXPECT_DOUBLE_EQ(parsed->mesh.cell, 0.03);
  EXPECT_DOUBLE_EQ(parsed->refit_share, 0.6);
  EXPECT_DOUBLE_EQ(parsed->match.rotation_prior, 0);
  EXPECT_DOUBLE_EQ(parsed->mixed_pixel_tolerance, 0.02);
  EXPECT_DOUBLE_EQ(parsed->mixed_pixel_beams, 2);
  EXPECT_DOUBLE_EQ(parsed->context_ring, 0.5);
  EXPECT_DOUBLE_EQ(parsed->max_context_free, 0.2);
}

// A long wall on a capped grid: the cells grow far beyond sigma and the
// grid must still hold every point (this read past the grid before).
TEST(MeshPoints, ALargeCloudOnACappedGridStaysInside) {
  cloud::Points wall;
  for (float x = 0; x <= 60; x += 0.05f) {
    for (float z = 0; z <= 10; z += 0.05f) wall.emplace_back(x, 0.3f * std::sin(x), z);
  }
  MeshOptions options;
  options.max_cells = 1 << 16;  // Cells of about 0.5 m.
  auto mesh = MeshPoints(wall, options);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
}

TEST(MeshPoints, APlaneBecomesAThinShellAroundIt) {
  cloud::Points plane;
  for (float x = 0; x <= 1; x += 0.02f) {
    for (float y = 0; y <= 1; y += 0.02f) plane.emplace_back(x, y, 0);
  }
  auto mesh = MeshPoints(plane, MeshOptions());
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_FALSE(mesh->triangles.empty());
  double max_offset = 0;
  for (const auto& v : mesh->vertices) max_offset = std::max(max_offset, double(std::abs(v.z())));
  EXPECT_LT(max_offset, 0.03);
  EXPECT_GT(max_offset, 0.01);
  EXPECT_NEAR(mesh->Area(), 2.0, 0.25);  // Both sides of the unit square.
  EXPECT_FALSE(MeshPoints({}, MeshOptions()).ok());
}

TEST(FindEntities, SplitsByGapsAndDropsSmallRegions) {
  cloud::Points points;
  std::vector<int32_t> labels;
  for (int i = 0; i < 50; ++i) points.emplace_back(i * 0.05f, 0, 0), labels.push_back(1);
  for (int i = 0; i < 50; ++i) points.emplace_back(10 + i * 0.05f, 0, 0), labels.push_back(1);
  for (int i = 0; i < 5; ++i) points.emplace_back(20 + i * 0.05f, 0, 0), labels.push_back(1);
  points.emplace_back(NAN, 0, 0), labels.push_back(1);
  auto regions = FindEntities(points, labels, {1}, 0.1, 10);
  ASSERT_TRUE(regions.ok()) << regions.status();
  ASSERT_EQ(regions->size(), 2u);
  auto automatic = FindEntities(points, labels, {1}, 0, 10);  // 3 x 5 cm spacing.
  ASSERT_TRUE(automatic.ok()) << automatic.status();
  EXPECT_EQ(automatic->size(), 2u);
  EXPECT_EQ((*regions)[0].indices.size(), 50u);
  EXPECT_EQ((*regions)[1].indices.front(), 50u);
}

}  // namespace
}  // namespace percept::completion

namespace percept::completion {
namespace {

// A 1.0 x 1.4 m opening in the plane y = 0 whose back (what a laser sees
// through the glass) is `depth` metres behind it, with a bottom and a side
// reveal seen at a grazing angle (points twice as far apart).
cloud::Points OpeningSeenTo(float depth) {
  cloud::Points out;
  const float w = 1.0f, h = 1.4f, step = 0.03f;
  for (float u = -w / 2; u <= w / 2; u += step) {
    for (float v = -h / 2; v <= h / 2; v += step) out.emplace_back(u, depth, v);
  }
  for (float d = 0; d < depth; d += 2 * step) {
    for (float u = -w / 2; u <= w / 2; u += 2 * step) out.emplace_back(u, d, -h / 2);
    for (float v = -h / 2; v <= h / 2; v += 2 * step) out.emplace_back(-w / 2, d, v);
  }
  return out;
}

TEST(FitPlaneBox, TheFrameFollowsTheOpeningNotHowDeepItWasSeen) {
  for (float depth : {0.3f, 1.1f}) {
    const cloud::Points points = OpeningSeenTo(depth);
    const OrientedBox box = FitPlaneBox(points, 0.03);
    // The third axis is the opening's normal, the edges its height and width.
    EXPECT_GT(std::abs(box.frame.linear().col(2).y()), 0.99f) << depth;
    EXPECT_NEAR(box.size[0], 1.4f, 0.05f) << depth;
    EXPECT_NEAR(box.size[1], 1.0f, 0.05f) << depth;
    EXPECT_NEAR(box.size[2], depth, 0.05f) << depth;
  }
  const cloud::Points shallow = OpeningSeenTo(0.3f), deep = OpeningSeenTo(1.1f);
  const auto a = EntityFeatures(shallow, FitPlaneBox(shallow, 0.03));
  const auto b = EntityFeatures(deep, FitPlaneBox(deep, 0.03));
  // Area and edge ratio do not move; the radius (about the points'
  // centroid, as in the paper) still moves with where the points are.
  EXPECT_NEAR(a[0], b[0], 0.03);
  EXPECT_NEAR(a[1], b[1], 0.03);
  EXPECT_NEAR(a[2], b[2], 0.1);
  // The principal axes of the deep one do not have the opening's normal.
  EXPECT_LT(std::abs(FitBox(deep).frame.linear().col(2).y()), 0.9f);
}

TEST(FitPlaneBox, FewPointsFallBackToThePrincipalAxes) {
  const cloud::Points line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const OrientedBox box = FitPlaneBox(line, 0.03);
  EXPECT_NEAR(box.size[0], 2.0f, 1e-4f);
}

}  // namespace
}  // namespace percept::completion
