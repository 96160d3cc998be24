#include "core/sim/simulate.h"

#include <filesystem>
#include <fstream>
#include <memory>

#include <opencv2/imgcodecs.hpp>

#include "absl/strings/str_cat.h"
#include "core/cloud/io.h"
#include "core/sim/kinect.h"
#include "core/sim/laser.h"
#include "core/sim/ray_caster.h"
#include "core/sim/scenes.h"
#include "core/sim/tof.h"

namespace percept::sim {
namespace {

struct Sensors {
  LaserOptions laser;
  TofOptions tof;
  KinectOptions kinect;
  ParamList Params(const std::string& sensor) {
    if (sensor == "laser") return laser.Params();
    if (sensor == "tof") return tof.Params();
    return kinect.Params();
  }
};

absl::Status ApplyParams(const SimRequest& r, const std::string& sensor, Sensors* sensors,
                         SceneOptions* scene) {
  ParamList sensor_params = sensors->Params(sensor);
  auto family_params = FamilyParams(r.family, scene);
  if (!family_params.ok()) return family_params.status();
  for (const auto& [key, value] : r.params) {
    absl::Status s = SetParam(sensor_params, key, value);
    if (absl::IsNotFound(s)) s = SetParam(*family_params, key, value);
    if (absl::IsNotFound(s)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "unknown param '", key, "'; ", sensor, " params: ", ParamNames(sensor_params), "; ",
          r.family, " params: ", ParamNames(*family_params)));
    }
    if (!s.ok()) return s;
  }
  return absl::OkStatus();
}

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json PoseJson(const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.linear());
  return {{"translation", Vec(pose.translation())}, {"quaternion", {q.w(), q.x(), q.y(), q.z()}}};
}

nlohmann::json ObjectJson(const Object& o) {
  nlohmann::json j = {{"instance", o.instance}, {"label", o.label},   {"class", o.name},
                      {"kind", o.kind},         {"parent", o.parent}, {"pose", PoseJson(o.pose)}};
  j["box"] = {{"center", Vec(o.pose * o.box_center)},
              {"size", Vec(o.box_size)},
              {"quaternion", PoseJson(o.pose)["quaternion"]}};
  if (o.temperature != 0) j["temperature"] = o.temperature;
  return j;
}

nlohmann::json CameraJson(const CameraModel& c) {
  return {{"name", c.name}, {"width", c.width}, {"height", c.height}, {"fx", c.fx},
          {"fy", c.fy},     {"cx", c.cx},       {"cy", c.cy},         {"pose", PoseJson(c.pose)}};
}

}  // namespace

absl::StatusOr<Simulation> Simulate(const SimRequest& r) {
  const std::vector<std::string> meant = FamilySensors(r.family);
  if (meant.empty()) {
    return absl::NotFoundError(absl::StrCat("unknown scene family '", r.family,
                                            "' (facade, tabletop, room, kitchen, localization)"));
  }
  const std::string sensor = r.sensor.empty() ? meant.front() : r.sensor;
  if (sensor != "laser" && sensor != "tof" && sensor != "kinect") {
    return absl::NotFoundError(absl::StrCat("unknown sensor '", sensor, "' (laser, tof, kinect)"));
  }
  Sensors sensors;
  SceneOptions scene_options;
  scene_options.seed = r.seed;
  if (absl::Status s = ApplyParams(r, sensor, &sensors, &scene_options); !s.ok()) return s;
  sensors.laser.seed = sensors.tof.seed = sensors.kinect.seed = r.seed;
  auto scene = MakeScene(r.family, scene_options);
  if (!scene.ok()) return scene.status();
  Simulation sim{std::move(*scene), {}};
  auto caster = RayCaster::Create(sim.scene);
  if (!caster.ok()) return caster.status();
  absl::StatusOr<SensorOutput> out =
      sensor == "laser" ? ScanLaser(**caster, sim.scene.laser_pose, sensors.laser)
      : sensor == "tof" ? CaptureTof(**caster, sim.scene.camera_pose, sensors.tof)
                        : CaptureKinect(**caster, sim.scene.camera_pose, sensors.kinect);
  if (!out.ok()) return out.status();
  sim.output = std::move(*out);
  sim.output.cloud.frame_id = absl::StrCat("sim_", r.family);
  return sim;
}

nlohmann::json GroundTruthJson(const Scene& scene, const SensorOutput& output, uint64_t seed) {
  nlohmann::json j = {{"family", scene.family}, {"seed", seed}, {"sensor", output.sensor}};
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& [id, name] : scene.classes) classes[std::to_string(id)] = name;
  j["classes"] = classes;
  j["objects"] = nlohmann::json::array();
  for (const Object& o : scene.objects) j["objects"].push_back(ObjectJson(o));
  j["fixtures"] = nlohmann::json::array();
  for (const Fixture& f : scene.fixtures) {
    j["fixtures"].push_back({{"type", f.kind == Fixture::Kind::kHandle ? "handle" : "knob"},
                             {"instance", f.instance},
                             {"parent", f.parent},
                             {"position", Vec(f.position)},
                             {"axis", Vec(f.axis)},
                             {"length", f.length}});
  }
  j["hinges"] = nlohmann::json::array();
  for (const Hinge& h : scene.hinges) {
    j["hinges"].push_back(
        {{"door", h.door}, {"side", h.side}, {"point", Vec(h.point)}, {"axis", Vec(h.axis)}});
  }
  j["ambient_temperature"] = scene.ambient_temperature;
  j["sensor_pose"] = PoseJson(output.pose);
  j["calibration"] = {{"cameras", nlohmann::json::array()}};
  for (const CameraModel& c : output.cameras) j["calibration"]["cameras"].push_back(CameraJson(c));
  j["files"] = {{"cloud", "cloud.pcd"}, {"images", nlohmann::json::object()}};
  for (const NamedImage& image : output.images) {
    j["files"]["images"][image.name] = {{"file", image.name + ".png"}, {"camera", image.camera}};
  }
  j["rays"] = output.rays;
  j["points"] = output.cloud.size();
  return j;
}

absl::Status WriteCapture(const Simulation& sim, uint64_t seed, const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error)
    return absl::PermissionDeniedError(absl::StrCat("cannot create ", dir, ": ", error.message()));
  const std::filesystem::path root(dir);
  if (absl::Status s = cloud::WritePcd(sim.output.cloud, (root / "cloud.pcd").string()); !s.ok())
    return s;
  for (const NamedImage& image : sim.output.images) {
    const std::string path = (root / (image.name + ".png")).string();
    bool ok = false;
    try {
      ok = cv::imwrite(path, image.image);
    } catch (const cv::Exception& e) {
      return absl::InternalError(absl::StrCat("cannot write ", path, ": ", e.what()));
    }
    if (!ok) return absl::PermissionDeniedError(absl::StrCat("cannot write ", path));
  }
  const std::string path = (root / "ground_truth.json").string();
  std::ofstream out(path);
  out << GroundTruthJson(sim.scene, sim.output, seed).dump(2) << "\n";
  if (!out) return absl::PermissionDeniedError(absl::StrCat("cannot write ", path));
  return absl::OkStatus();
}

}  // namespace percept::sim
