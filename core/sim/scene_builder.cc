#include "core/sim/scene_builder.h"

#include <algorithm>
#include <set>

namespace percept::sim::internal {

Eigen::Isometry3d Pose(const Eigen::Vector3d& t, double yaw) { return Pose(t, 0, 0, yaw); }

Eigen::Isometry3d Pose(const Eigen::Vector3d& t, double roll, double pitch, double yaw) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = t;
  pose.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  return pose;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() << x, y, z;
  pose.translation() = eye;
  return pose;
}

Eigen::Isometry3d LaserFacing(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                              double pitch) {
  const Eigen::Vector3d d = target - eye;
  return Pose(eye, 0, -pitch, std::atan2(d.y(), d.x()));
}

Material Matte(const Eigen::Vector3f& color, float reflectance) {
  Material m;
  m.color = color;
  m.reflectance = reflectance;
  return m;
}

Material Glass() {
  Material m = Matte({0.75f, 0.85f, 0.9f}, 0.08f);
  m.transparent = true;
  return m;
}

Material Metal() {
  Material m = Matte({0.8f, 0.8f, 0.82f}, 0.35f);
  m.specular = true;
  return m;
}

Mesh PanelWithHoles(const Eigen::Vector2d& size, const std::vector<Eigen::AlignedBox2d>& holes) {
  std::set<double> xs = {-size.x() / 2, size.x() / 2}, ys = {-size.y() / 2, size.y() / 2};
  for (const Eigen::AlignedBox2d& h : holes) {
    xs.insert(std::clamp(h.min().x(), -size.x() / 2, size.x() / 2));
    xs.insert(std::clamp(h.max().x(), -size.x() / 2, size.x() / 2));
    ys.insert(std::clamp(h.min().y(), -size.y() / 2, size.y() / 2));
    ys.insert(std::clamp(h.max().y(), -size.y() / 2, size.y() / 2));
  }
  const std::vector<double> x(xs.begin(), xs.end()), y(ys.begin(), ys.end());
  Mesh panel;
  for (size_t i = 0; i + 1 < x.size(); ++i) {
    for (size_t j = 0; j + 1 < y.size(); ++j) {
      const Eigen::Vector2d centre((x[i] + x[i + 1]) / 2, (y[j] + y[j + 1]) / 2);
      const bool hole = std::any_of(holes.begin(), holes.end(), [&](const Eigen::AlignedBox2d& h) {
        return h.contains(centre);
      });
      if (hole || x[i + 1] - x[i] < 1e-9 || y[j + 1] - y[j] < 1e-9) continue;
      const Mesh cell = MakePlane({x[i + 1] - x[i], y[j + 1] - y[j]});
      panel.Append(cell, Pose({centre.x(), centre.y(), 0}));
    }
  }
  return panel;
}

Builder::Builder(std::string family, uint64_t seed) : rng_(seed * 0x2545F4914F6CDD1Dull + 17) {
  scene_.family = std::move(family);
}

Eigen::Vector3f Builder::Color(float lo, float hi) {
  return Eigen::Vector3f(static_cast<float>(Uniform(lo, hi)), static_cast<float>(Uniform(lo, hi)),
                         static_cast<float>(Uniform(lo, hi)));
}

void Builder::Part(const Mesh& mesh, const Eigen::Isometry3d& pose, const Material& material,
                   int32_t label, int32_t instance) {
  scene_.AddMesh(mesh, pose, Surface{material, label, instance});
}

int32_t Builder::Object(int32_t label, const Eigen::Isometry3d& pose,
                        const Eigen::Vector3d& box_center, const Eigen::Vector3d& box_size,
                        std::string kind, int32_t parent) {
  sim::Object o;
  o.label = label;
  const auto it = scene_.classes.find(label);
  o.name = it == scene_.classes.end() ? "" : it->second;
  o.pose = pose;
  o.box_center = box_center;
  o.box_size = box_size;
  o.kind = std::move(kind);
  o.parent = parent;
  return scene_.AddObject(std::move(o));
}

}  // namespace percept::sim::internal
