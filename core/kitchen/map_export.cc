#include "core/kitchen/map_export.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"

namespace percept::kitchen {
namespace {

void Set(const Eigen::Vector3f& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

Eigen::Vector3f Normal(const RegionGeometry& g) { return g.u.cross(g.v).normalized(); }

Eigen::Vector3f Centre(const RegionGeometry& g) {
  return g.At((g.u_min + g.u_max) / 2, (g.v_min + g.v_max) / 2);
}

Eigen::Quaternionf FaceRotation(const RegionGeometry& g) {
  Eigen::Matrix3f r;
  r.col(0) = g.u;
  r.col(1) = g.v;
  r.col(2) = Normal(g);
  return Eigen::Quaternionf(r).normalized();
}

std::string Pose(const Eigen::Vector3f& p, const Eigen::Quaternionf& q) {
  const Eigen::Vector3f rpy = q.toRotationMatrix().eulerAngles(2, 1, 0).reverse();
  std::ostringstream s;
  s << p.x() << " " << p.y() << " " << p.z() << " " << rpy.x() << " " << rpy.y() << " " << rpy.z();
  return s.str();
}

std::string BoxGeometry(float x, float y, float z) {
  std::ostringstream s;
  s << "<geometry><box><size>" << x << " " << y << " " << z << "</size></box></geometry>";
  return s.str();
}

}  // namespace

v1::Mesh RegionMesh(const MapRegion& m, const cloud::Points& points) {
  v1::Mesh mesh;
  mesh.set_label(m.label);
  const RegionGeometry& g = m.geometry;
  const double leaf = m.region.leaf > 0 ? m.region.leaf : 0.02;
  std::map<std::pair<int, int>, uint32_t> corner;
  auto vertex = [&](int i, int j) {
    const auto [it, added] =
        corner.emplace(std::make_pair(i, j), static_cast<uint32_t>(corner.size()));
    if (added) {
      const Eigen::Vector3f p = g.At(static_cast<float>(i * leaf), static_cast<float>(j * leaf));
      mesh.add_vertices(p.x());
      mesh.add_vertices(p.y());
      mesh.add_vertices(p.z());
    }
    return it->second;
  };
  std::map<std::pair<int, int>, bool> leaves;
  for (uint32_t k : m.region.points) {
    const int i = static_cast<int>(std::floor(g.u.dot(points[k]) / leaf));
    const int j = static_cast<int>(std::floor(g.v.dot(points[k]) / leaf));
    leaves[{i, j}] = true;
  }
  for (const auto& [ij, unused] : leaves) {
    const auto [i, j] = ij;
    const uint32_t a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1),
                   d = vertex(i, j + 1);
    for (uint32_t t : {a, b, c, a, c, d}) mesh.add_triangles(t);
  }
  return mesh;
}

void ToProto(const SemanticMap& map, const cloud::Points& points, v1::SemanticMap* proto) {
  proto->Clear();
  for (size_t i = 0; i < map.regions.size(); ++i) {
    const MapRegion& m = map.regions[i];
    v1::Segment* s = proto->add_regions();
    s->set_id(static_cast<uint32_t>(i));
    s->set_label(m.label == "furniture" ? -1 : MapClassIndex(m.label));
    s->mutable_point_indices()->Assign(m.region.points.begin(), m.region.points.end());
    Set(Centre(m.geometry), s->mutable_box()->mutable_center());
    Set({m.geometry.Width() / 2, m.geometry.Height() / 2, 0.01f},
        s->mutable_box()->mutable_half_extents());
    const Eigen::Quaternionf q = FaceRotation(m.geometry);
    auto* o = s->mutable_box()->mutable_orientation();
    o->set_w(q.w());
    o->set_x(q.x());
    o->set_y(q.y());
    o->set_z(q.z());
    Set(m.region.normal, s->mutable_plane()->mutable_normal());
    s->mutable_plane()->set_d(m.region.d);
    *proto->add_surfaces() = RegionMesh(m, points);
  }
  for (const DetectedFixture& f : map.fixtures) {
    v1::Fixture* p = proto->add_fixtures();
    p->set_type(f.kind == DetectedFixture::Kind::kHandle ? v1::Fixture::HANDLE : v1::Fixture::KNOB);
    Set(f.position, p->mutable_position());
    p->set_segment_id(static_cast<uint32_t>(f.region));
  }
  for (const DetectedHinge& h : map.hinges) {
    v1::Hinge* p = proto->add_hinges();
    p->set_segment_id(static_cast<uint32_t>(h.region));
    Set(h.point, p->mutable_axis_point());
    Set(h.axis, p->mutable_axis_direction());
  }
}

namespace {

Eigen::Vector3f Vec(const v1::Vector3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

std::string LabelName(const v1::Segment& s, const std::vector<std::string>& classes) {
  return s.label() >= 0 && s.label() < static_cast<int>(classes.size()) ? classes[s.label()]
                                                                        : "unlabeled";
}

Eigen::Quaternionf Rotation(const v1::Box& b) {
  return Eigen::Quaternionf(
      static_cast<float>(b.orientation().w()), static_cast<float>(b.orientation().x()),
      static_cast<float>(b.orientation().y()), static_cast<float>(b.orientation().z()));
}

}  // namespace

nlohmann::json ToJson(const v1::SemanticMap& map, const std::vector<std::string>& classes) {
  auto vec = [](const v1::Vector3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  nlohmann::json j;
  j["regions"] = nlohmann::json::array();
  for (const v1::Segment& s : map.regions()) {
    const auto& q = s.box().orientation();
    j["regions"].push_back(
        {{"id", s.id()},
         {"label", LabelName(s, classes)},
         {"points", s.point_indices_size()},
         {"plane", {{"normal", vec(s.plane().normal())}, {"d", s.plane().d()}}},
         {"box",
          {{"center", vec(s.box().center())},
           {"half_extents", vec(s.box().half_extents())},
           {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}}},
         {"mesh", absl::StrCat("meshes/region_", s.id(), "_", LabelName(s, classes), ".ply")}});
  }
  j["fixtures"] = nlohmann::json::array();
  for (const v1::Fixture& f : map.fixtures()) {
    j["fixtures"].push_back({{"type", f.type() == v1::Fixture::HANDLE ? "handle" : "knob"},
                             {"region", f.segment_id()},
                             {"position", vec(f.position())}});
  }
  j["hinges"] = nlohmann::json::array();
  for (const v1::Hinge& h : map.hinges()) {
    j["hinges"].push_back({{"region", h.segment_id()},
                           {"point", vec(h.axis_point())},
                           {"axis", vec(h.axis_direction())}});
  }
  return j;
}

std::string ToSdf(const v1::SemanticMap& map, const std::vector<std::string>& classes,
                  const std::string& model_name) {
  std::map<uint32_t, const v1::Hinge*> hinge_of;
  for (const v1::Hinge& h : map.hinges()) hinge_of[h.segment_id()] = &h;
  std::ostringstream s;
  s << "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">\n<model name=\"" << model_name << "\">\n"
    << "  <static>false</static>\n  <link name=\"structure\">\n";
  std::vector<const v1::Segment*> movable;
  for (const v1::Segment& r : map.regions()) {
    const std::string label = LabelName(r, classes);
    if (label == "unlabeled") continue;
    if (label == "drawer" || hinge_of.count(r.id())) {
      movable.push_back(&r);
      continue;
    }
    const Eigen::Vector3f half = Vec(r.box().half_extents());
    s << "    <collision name=\"" << label << "_" << r.id() << "\"><pose>"
      << Pose(Vec(r.box().center()), Rotation(r.box())) << "</pose>"
      << BoxGeometry(2 * half.x(), 2 * half.y(), 2 * half.z()) << "</collision>\n";
  }
  s << "  </link>\n";
  for (const v1::Segment* r : movable) {
    const std::string link = absl::StrCat(LabelName(*r, classes), "_", r->id());
    const Eigen::Vector3f half = Vec(r->box().half_extents()), centre = Vec(r->box().center());
    const std::string box = BoxGeometry(2 * half.x(), 2 * half.y(), 2 * half.z());
    s << "  <link name=\"" << link << "\"><pose>" << Pose(centre, Rotation(r->box()))
      << "</pose><inertial><mass>2</mass></inertial><collision name=\"c\">" << box
      << "</collision><visual name=\"v\">" << box << "</visual></link>\n";
    const auto hinge = hinge_of.find(r->id());
    if (hinge != hinge_of.end()) {
      // The joint pose is in the child link's frame; the axis in the model's.
      const Eigen::Vector3f local =
          Rotation(r->box()).conjugate() * (Vec(hinge->second->axis_point()) - centre);
      const Eigen::Vector3f axis = Vec(hinge->second->axis_direction());
      s << "  <joint name=\"" << link << "_hinge\" type=\"revolute\"><parent>structure</parent>"
        << "<child>" << link << "</child><pose>" << local.x() << " " << local.y() << " "
        << local.z() << " 0 0 0</pose><axis><xyz>" << axis.x() << " " << axis.y() << " " << axis.z()
        << "</xyz><use_parent_model_frame>true</use_parent_model_frame><limit>"
        << "<lower>-1.7</lower><upper>1.7</upper></limit></axis></joint>\n";
    } else {
      const Eigen::Vector3f n = Vec(r->plane().normal());
      s << "  <joint name=\"" << link << "_slide\" type=\"prismatic\"><parent>structure</parent>"
        << "<child>" << link << "</child><axis><xyz>" << n.x() << " " << n.y() << " " << n.z()
        << "</xyz><use_parent_model_frame>true</use_parent_model_frame><limit><lower>0</lower>"
        << "<upper>0.45</upper></limit></axis></joint>\n";
    }
  }
  s << "</model>\n</sdf>\n";
  return s.str();
}

absl::Status WriteMap(const v1::SemanticMap& map, const std::vector<std::string>& classes,
                      const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(dir) / "meshes", ec);
  if (ec)
    return absl::InvalidArgumentError(absl::StrCat("cannot create ", dir, ": ", ec.message()));
  {
    std::ofstream json(std::filesystem::path(dir) / "map.json");
    json << ToJson(map, classes).dump(2) << "\n";
    std::ofstream sdf(std::filesystem::path(dir) / "map.sdf");
    sdf << ToSdf(map, classes, "kitchen");
    if (!json || !sdf) return absl::InternalError(absl::StrCat("cannot write into ", dir));
  }
  for (int i = 0; i < map.regions_size() && i < map.surfaces_size(); ++i) {
    const v1::Segment& r = map.regions(i);
    const v1::Mesh& mesh = map.surfaces(i);
    std::ofstream ply(std::filesystem::path(dir) / "meshes" /
                      absl::StrCat("region_", r.id(), "_", LabelName(r, classes), ".ply"));
    ply << "ply\nformat ascii 1.0\nelement vertex " << mesh.vertices_size() / 3
        << "\nproperty float x\nproperty float y\nproperty float z\nelement face "
        << mesh.triangles_size() / 3 << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (int v = 0; v + 2 < mesh.vertices_size(); v += 3)
      ply << mesh.vertices(v) << " " << mesh.vertices(v + 1) << " " << mesh.vertices(v + 2) << "\n";
    for (int t = 0; t + 2 < mesh.triangles_size(); t += 3)
      ply << "3 " << mesh.triangles(t) << " " << mesh.triangles(t + 1) << " "
          << mesh.triangles(t + 2) << "\n";
    if (!ply) return absl::InternalError(absl::StrCat("cannot write meshes into ", dir));
  }
  return absl::OkStatus();
}

}  // namespace percept::kitchen
