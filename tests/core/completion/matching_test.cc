// Entity poses (core/completion/matching.h): a window niche moved, turned
// and flipped is registered back onto its reference; a row of niches that
// each show only the reveal facing the sensor (as in a facade scan) is
// registered consistently; PlaneNormals finds an entity's planes.
#include "core/completion/matching.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/completion/shape.h"

namespace percept::completion {
namespace {

constexpr float kPi = 3.14159265f;

// A niche in its own frame (x right, y into the wall, z up; opening centre
// at the origin): 1.0 x 1.4 m opening, 0.6 m deep, points every `step`
// metres on the back, the top and bottom reveals, a frame bar all round at
// 0.12 m and a transom bar at 0.3 m above the centre (so no half turn maps
// it onto itself). `left` / `right`: whether that side reveal was seen.
cloud::Points Niche(float step, bool left, bool right, uint32_t seed) {
  const float w = 1.0f, h = 1.4f, depth = 0.6f, recess = 0.12f, bar = 0.06f;
  std::mt19937 random(seed);
  std::normal_distribution<float> noise(0, 0.003f);
  cloud::Points out;
  const auto add = [&](float x, float y, float z) {
    out.emplace_back(x + noise(random), y + noise(random), z + noise(random));
  };
  for (float u = -w / 2; u <= w / 2; u += step) {
    for (float v = -h / 2; v <= h / 2; v += step) add(u, depth, v);
    for (float d = 0; d <= depth; d += step) add(u, d, -h / 2), add(u, d, h / 2);
    for (float t = 0; t < bar; t += step / 2) {
      add(u, recess, h / 2 - t), add(u, recess, -h / 2 + t), add(u, recess, 0.3f + t);
    }
  }
  for (float v = -h / 2; v <= h / 2; v += step) {
    for (float d = 0; d <= depth; d += step) {
      if (left) add(-w / 2, d, v);
      if (right) add(w / 2, d, v);
    }
    for (float t = 0; t < bar; t += step / 2) add(-w / 2 + t, recess, v), add(w / 2 - t, recess, v);
  }
  return out;
}

cloud::Points Moved(const cloud::Points& points, const Eigen::Isometry3f& pose) {
  cloud::Points out;
  for (const auto& p : points) out.push_back(pose * p);
  return out;
}

Eigen::Isometry3f Pose(float x, float y, float z, float turn_about_normal, float tilt) {
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.linear() = (Eigen::AngleAxisf(turn_about_normal, Eigen::Vector3f::UnitY()) *
                Eigen::AngleAxisf(tilt, Eigen::Vector3f::UnitX()))
                   .matrix();
  t.translation() = Eigen::Vector3f(x, y, z);
  return t;
}

// Position error at the niche's corners (metres) and angle error (degrees)
// of `found` (entity -> reference) against the truth `entity_pose`
// (reference frame -> entity place).
std::pair<float, float> Errors(const Eigen::Isometry3f& found,
                               const Eigen::Isometry3f& entity_pose) {
  const Eigen::Isometry3f residual = found * entity_pose;  // Identity when right.
  float worst = 0;
  for (float x : {-0.5f, 0.5f}) {
    for (float z : {-0.7f, 0.7f}) {
      const Eigen::Vector3f c(x, 0, z);
      worst = std::max(worst, (residual * c - c).norm());
    }
  }
  return {worst, Eigen::AngleAxisf(residual.linear()).angle() * 180 / kPi};
}

// Entities turned on purpose: no preference for the unturned pose.
MatchOptions NoRotationPrior() {
  MatchOptions o;
  o.rotation_prior = 0;
  return o;
}

TEST(MatchTarget, AMovedTurnedOrFlippedNicheIsRegisteredBack) {
  const cloud::Points reference = Niche(0.02f, true, true, 1);
  const MatchTarget target(reference, FitPlaneBox(reference, 0.03), NoRotationPrior());
  const Eigen::Isometry3f poses[] = {
      Pose(0.07f, 0.04f, -0.05f, 0, 0),              // Shifted.
      Pose(3.0f, 0.0f, 3.2f, 0.05f, 0.03f),          // Another floor, turned 3 and 2 degrees.
      Pose(-2.5f, 0.02f, 0.1f, kPi, 0),              // Half turn about the normal.
      Pose(1.0f, 0.5f, -0.3f, kPi / 2 + 0.02f, 0)};  // A quarter turn.
  for (const auto& pose : poses) {
    const cloud::Points entity = Moved(Niche(0.025f, true, true, 2), pose);
    const Match m = target.Align(entity, FitPlaneBox(entity, 0.03));
    const auto [position, angle] = Errors(m.entity_to_reference, pose);
    EXPECT_LT(position, 0.01f) << pose.matrix();
    EXPECT_LT(angle, 1.0f) << pose.matrix();
    EXPECT_GT(m.inlier_share, 0.9);
  }
}

// The default rotation prior prefers the unturned pose where a turned one
// fits nearly as well: a niche turned half about its normal differs from
// the unturned one only by its off-centre transom, so it is laid onto the
// reference unturned (inliers but the transom), not turned back.
TEST(MatchTarget, TheRotationPriorKeepsANearSymmetricNicheUnturned) {
  const cloud::Points reference = Niche(0.02f, true, true, 1);
  const MatchTarget target(reference, FitPlaneBox(reference, 0.03), MatchOptions());
  const Eigen::Isometry3f pose = Pose(-2.5f, 0.02f, 0.1f, kPi, 0);
  const cloud::Points entity = Moved(Niche(0.025f, true, true, 2), pose);
  const Match m = target.Align(entity, FitPlaneBox(entity, 0.03));
  EXPECT_LT(Eigen::AngleAxisf(m.entity_to_reference.linear()).angle(), 0.05f);
  EXPECT_GT(std::get<1>(Errors(m.entity_to_reference, pose)), 179.0f);
  EXPECT_GT(m.inlier_share, 0.8);
}

TEST(MatchTarget, ANicheWithItsRightPartOccludedIsRegisteredBack) {
  const cloud::Points reference = Niche(0.02f, true, true, 1);
  const MatchTarget target(reference, FitPlaneBox(reference, 0.03), NoRotationPrior());
  for (float turn : {0.0f, kPi}) {
    const Eigen::Isometry3f pose = Pose(-5.0f, 0.03f, 1.5f, turn, 0);
    cloud::Points entity;
    for (const auto& p : Niche(0.025f, true, true, 4)) {
      if (p.x() < 0.1f) entity.push_back(pose * p);  // 40 % of the width cut away.
    }
    const Match m = target.Align(entity, FitPlaneBox(entity, 0.03));
    const auto [position, angle] = Errors(m.entity_to_reference, pose);
    EXPECT_LT(position, 0.01f) << turn;
    EXPECT_LT(angle, 1.0f) << turn;
  }
}

TEST(RegisterMembers, NichesSeenFromEitherSideAreRegisteredTogether) {
  // A row of niches left and right of a sensor in front of the middle: the
  // left ones show their right reveal, the right ones their left reveal,
  // the middle one both. The reference (first) is the far left one.
  std::vector<cloud::Points> members;
  std::vector<OrientedBox> boxes;
  std::vector<Eigen::Isometry3f> truth;
  const float xs[] = {-6, -3.5f, -1, 1.5f, 4, 6.5f};
  for (size_t i = 0; i < 6; ++i) {
    const bool middle = i == 2;
    const Eigen::Isometry3f pose = Pose(xs[i], 0.01f * i, 0.02f * (i % 2), 0, 0);
    members.push_back(Moved(Niche(0.03f, xs[i] > 0 || middle, xs[i] < 0 || middle, 10 + i), pose));
    boxes.push_back(FitPlaneBox(members.back(), 0.03));
    truth.push_back(pose);
  }
  const std::vector<Match> poses = RegisterMembers(members, boxes, MatchOptions());
  ASSERT_EQ(poses.size(), members.size());
  for (size_t i = 1; i < members.size(); ++i) {
    // entity -> reference = truth[0] * truth[i]^-1 in world terms.
    const Eigen::Isometry3f relative = truth[0].inverse() * poses[i].entity_to_reference * truth[i];
    const auto [position, angle] = Errors(relative, Eigen::Isometry3f::Identity());
    EXPECT_LT(position, 0.01f) << "member " << i;
    EXPECT_LT(angle, 1.0f) << "member " << i;
  }
}

TEST(MatchTarget, MaxInlierShareBoundsTheShareOfAnyPose) {
  const cloud::Points reference = Niche(0.02f, true, true, 1);
  const MatchTarget target(reference, FitPlaneBox(reference, 0.03), MatchOptions());
  // A niche like the reference fits whole under some pose.
  const cloud::Points niche = Moved(Niche(0.025f, true, true, 2), Pose(3, 0, 1, kPi, 0));
  EXPECT_EQ(target.MaxInlierShare(niche), 1.0);
  // A wall 20 m x 4 m: a niche-sized ball (2 m across) holds a small part
  // of it, 2 x 2 cells of about 2 m.
  cloud::Points wall;
  for (float x = 0; x < 20; x += 0.1f) {
    for (float z = 0; z < 4; z += 0.1f) wall.emplace_back(x, 0, z);
  }
  const double bound = target.MaxInlierShare(wall);
  EXPECT_GT(bound, 0.0);
  EXPECT_LT(bound, 0.25);
  EXPECT_LE(target.Align(wall, FitPlaneBox(wall, 0.03)).inlier_share, bound);
  for (const Eigen::Isometry3f& pose : {Pose(0, 0, 0, 0, 0), Pose(-4, 0.3f, 2, 0.3f, 0.2f)}) {
    EXPECT_LE(target.Refine(wall, pose).inlier_share, bound);
  }
  EXPECT_EQ(target.MaxInlierShare({}), 0.0);
}

TEST(PlaneNormals, FindsAnEntitysPlanesLargestFirst) {
  const cloud::Points niche = Niche(0.02f, true, false, 3);
  const std::vector<Eigen::Vector3f> normals = PlaneNormals(niche, 0.01, 3, 0.1);
  ASSERT_GE(normals.size(), 2u);
  EXPECT_GT(std::abs(normals[0].y()), 0.99f);  // The back.
  EXPECT_LT(std::abs(normals[1].y()), 0.1f);   // A reveal.
  EXPECT_TRUE(PlaneNormals(cloud::Points(5, Eigen::Vector3f::Zero()), 0.01).empty());
}

}  // namespace
}  // namespace percept::completion
