// percept localize, percept eval localize: object localization through the
// server (a CASCADE model, the Localize RPC; cascade paper).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "clients/cli/commands.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/cloud/proto_convert.h"
#include "core/localize/detect.h"
#include "core/localize/model_proto.h"
#include "core/localize/render.h"
#include "core/localize/samples.h"

namespace percept::cli {
namespace {

namespace fs = std::filesystem;

std::optional<std::map<std::string, std::string>> ParsePairs(
    const std::vector<std::string>& pairs) {
  std::map<std::string, std::string> out;
  for (const auto& pair : pairs) {
    const size_t eq = pair.find('=');
    if (eq == std::string::npos || eq == 0) return std::nullopt;
    out[pair.substr(0, eq)] = pair.substr(eq + 1);
  }
  return out;
}

grpc::Status LocalizeCloud(v1::Perception::Stub& stub, const v1::ModelRef& ref,
                           const cloud::PointCloud& cloud,
                           const std::map<std::string, std::string>& options,
                           const std::vector<std::string>& classes,
                           v1::LocalizeResponse* response) {
  v1::LocalizeRequest request;
  *request.mutable_model() = ref;
  request.mutable_options()->insert(options.begin(), options.end());
  for (const auto& c : classes) request.add_object_classes(c);
  cloud::ToProto(cloud, request.mutable_cloud()->mutable_cloud());
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  return stub.Localize(&context, request, response);
}

Eigen::Isometry3d ToIsometry(const v1::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const auto& q = pose.orientation();
  t.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position().x(), pose.position().y(), pose.position().z());
  return t;
}

nlohmann::json DetectionJson(const v1::Detection& d) {
  nlohmann::json j = {
      {"class", d.object_class()},
      {"view", d.view()},
      {"image_box",
       {d.image_box().x(), d.image_box().y(), d.image_box().width(), d.image_box().height()}},
      {"neighbors", d.neighbors()},
      {"points", d.inliers()},
      {"localized", d.localized()}};
  if (!d.localized()) return j;
  const auto& p = d.pose().position();
  const auto& q = d.pose().orientation();
  j["pose"] = {{"translation", {p.x(), p.y(), p.z()}},
               {"quaternion", {q.w(), q.x(), q.y(), q.z()}}};
  j["d"] = d.d();
  j["d_mu"] = d.d_mu();
  j["d_sigma"] = d.d_sigma();
  j["fitness"] = d.quality();
  j["icp_rms"] = d.icp_error();
  const auto& c = d.box().center();
  const auto& h = d.box().half_extents();
  j["box"] = {{"center", {c.x(), c.y(), c.z()}}, {"half_extents", {h.x(), h.y(), h.z()}}};
  return j;
}

nlohmann::json SecondsJson(const v1::Timing& timing) {
  return std::map<std::string, double>(timing.seconds().begin(), timing.seconds().end());
}

struct LocalizeOptions {
  std::string model, in, out;
  std::vector<std::string> options;
  std::string classes;
};

std::vector<std::string> SplitClasses(const std::string& text) {
  return absl::StrSplit(text, ',', absl::SkipWhitespace());
}

int Localize(const Globals& globals, const LocalizeOptions& o) {
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  const auto options = ParsePairs(o.options);
  if (!options) return UsageError("--option needs KEY=VALUE");
  auto cloud = cloud::ReadCloud(o.in);
  if (!cloud.ok()) return Fail(cloud.status());
  auto stub = Connect(globals.server);
  v1::LocalizeResponse response;
  if (const grpc::Status s =
          LocalizeCloud(*stub, *ref, *cloud, *options, SplitClasses(o.classes), &response);
      !s.ok())
    return Fail(s);
  nlohmann::json detections = nlohmann::json::array();
  for (const auto& d : response.detections()) detections.push_back(DetectionJson(d));
  const nlohmann::json out = {
      {"model", {{"name", response.model().name()}, {"version", response.model().version()}}},
      {"in", o.in},
      {"detections", detections},
      {"seconds", SecondsJson(response.timing())}};
  std::ofstream file(o.out);
  file << out.dump(2) << "\n";
  if (!file) return Fail(absl::PermissionDeniedError(absl::StrCat("cannot write ", o.out)));
  std::printf("%s: %d detections (model %s:%llu) -> %s\n", o.in.c_str(), response.detections_size(),
              response.model().name().c_str(),
              static_cast<unsigned long long>(response.model().version()), o.out.c_str());
  for (const auto& d : response.detections()) {
    if (!d.localized()) {
      std::printf("  %-9s view %u box %dx%d at (%d, %d): not localized (%u points)\n",
                  d.object_class().c_str(), d.view(), d.image_box().width(), d.image_box().height(),
                  d.image_box().x(), d.image_box().y(), d.inliers());
      continue;
    }
    const auto& p = d.pose().position();
    std::printf("  %-9s view %u at (%.3f, %.3f, %.3f)  D %.1f cm  fitness %.2f  rms %.1f cm\n",
                d.object_class().c_str(), d.view(), p.x(), p.y(), p.z(), d.d() * 100, d.quality(),
                d.icp_error() * 100);
  }
  return kOk;
}

// ------------------------------------------------------------ eval localize

struct EvalLocalizeOptions {
  std::string model;
  std::vector<std::string> data;
  std::vector<std::string> options;
  bool json = false;
};

struct TruthObject {
  int class_index = -1;  // Into the model's class names; -1 another class.
  localize::ObjectBox box;
};

Eigen::Isometry3d PoseFromJson(const nlohmann::json& j) {
  const auto& t = j.at("translation");
  const auto& q = j.at("quaternion");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                                     q[3].get<double>())
                      .normalized()
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(t[0].get<double>(), t[1].get<double>(), t[2].get<double>());
  return pose;
}

// The capture's objects (ground_truth.json beside cloud.pcd, as percept sim writes).
absl::StatusOr<std::vector<TruthObject>> ReadTruth(const fs::path& file,
                                                   const cloud::LabelMap& map) {
  std::ifstream in(file);
  if (!in) return absl::NotFoundError(absl::StrCat(file.string(), ": missing"));
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    std::vector<TruthObject> out;
    for (const auto& o : j.at("objects")) {
      TruthObject t;
      t.class_index = map.ClassOf(o.at("label").get<int32_t>());
      t.box.instance = o.at("instance").get<int32_t>();
      t.box.pose = PoseFromJson(o.at("pose"));
      const auto& c = o.at("box").at("center");
      const auto& s = o.at("box").at("size");
      t.box.center = t.box.pose.inverse() *
                     Eigen::Vector3d(c[0].get<double>(), c[1].get<double>(), c[2].get<double>());
      t.box.size = {s[0].get<double>(), s[1].get<double>(), s[2].get<double>()};
      out.push_back(t);
    }
    return out;
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(file.string(), ": ", e.what()));
  }
}

struct Counts {
  int truth = 0, hits = 0, false_alarms = 0;
};

// IoU >= 0.4 with a valid truth box is a hit; overlapping (>= 0.2) an
// instance of the class that is not a valid sample is neither; the rest
// are false alarms (as percept_localize_eval).
void Score(const std::vector<cv::Rect>& found, const std::vector<localize::TruthBox>& truth, int c,
           Counts* counts) {
  std::vector<bool> hit(truth.size(), false);
  for (const auto& t : truth) counts->truth += t.class_index == c && t.valid;
  for (const cv::Rect& box : found) {
    int best = -1;
    double best_iou = 0, any = 0;
    for (size_t t = 0; t < truth.size(); ++t) {
      if (truth[t].class_index != c) continue;
      const double iou = localize::Overlap(box, truth[t].box);
      any = std::max(any, iou);
      if (truth[t].valid && iou >= 0.4 && iou > best_iou)
        best = static_cast<int>(t), best_iou = iou;
    }
    if (best >= 0)
      hit[best] = true;
    else if (any < 0.2)
      ++counts->false_alarms;
  }
  for (bool h : hit) counts->hits += h;
}

double Degrees(const Eigen::Matrix3d& r) {
  return Eigen::AngleAxisd(r).angle() * 180 / std::numbers::pi;
}

nlohmann::json Distribution(std::vector<double> v) {
  if (v.empty()) return {{"n", 0}};
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[static_cast<size_t>(q * (v.size() - 1) + 0.5)]; };
  return {{"n", v.size()},  {"p10", at(0.1)},   {"median", at(0.5)},
          {"p90", at(0.9)}, {"min", v.front()}, {"max", v.back()}};
}

// Probability that a random correct match has a smaller D than a random
// wrong one (the area under D's ROC curve; 0.5 = no separation).
double SeparationAuc(const std::vector<double>& correct, const std::vector<double>& wrong) {
  if (correct.empty() || wrong.empty()) return 0.5;
  double wins = 0;
  for (double c : correct)
    for (double w : wrong) wins += c < w ? 1 : c == w ? 0.5 : 0;
  return wins / (static_cast<double>(correct.size()) * wrong.size());
}

int EvalLocalize(const Globals& globals, const EvalLocalizeOptions& o) {
  auto ref = ParseModelRef(o.model);
  if (!ref.ok()) return UsageError(ref.status().message());
  auto overrides = ParsePairs(o.options);
  if (!overrides) return UsageError("--option needs KEY=VALUE");
  // Every view's detection is scored: no merging across views.
  (*overrides)["merge_distance"] = "0";
  auto stub = Connect(globals.server);
  std::string bytes;
  if (const grpc::Status s = DownloadModel(*stub, *ref, &bytes); !s.ok()) return Fail(s);
  v1::Model model;
  if (!model.ParseFromString(bytes))
    return Fail(grpc::Status(grpc::StatusCode::DATA_LOSS, "the exported model does not parse"));
  if (model.params_case() != v1::Model::kCascade)
    return UsageError(absl::StrCat("model ", FormatModelRef(*ref), " is not a cascade model"));
  auto localizer = localize::FromProto(model.cascade());
  if (!localizer.ok()) return Fail(localizer.status());
  auto map = cloud::FromProto(model.label_map());
  if (!map.ok()) return Fail(map.status());
  std::vector<localize::ObjectClass> classes;
  for (const auto& c : localizer->classes) classes.push_back(c.object);
  const size_t n = classes.size();
  std::vector<std::array<Counts, 3>> counts(n);  // joint, reflectance, depth
  nlohmann::json poses = nlohmann::json::array();
  std::vector<double> totals, d_correct, d_wrong;
  std::vector<int> localized(n, 0), within(n, 0);
  int images = 0;
  for (const std::string& item : o.data) {
    const fs::path cloud_path =
        fs::is_directory(item) ? fs::path(item) / "cloud.pcd" : fs::path(item);
    auto cloud = cloud::ReadCloud(cloud_path.string());
    if (!cloud.ok()) return Fail(cloud.status());
    auto truth = ReadTruth(cloud_path.parent_path() / "ground_truth.json", *map);
    if (!truth.ok()) return Fail(truth.status());
    auto raw = cloud::ReadIntField(*cloud, "label");
    auto instances = cloud::ReadIntField(*cloud, "instance");
    if (!raw.ok() || !instances.ok())
      return Fail(absl::InvalidArgumentError(
          absl::StrCat(cloud_path.string(), ": needs 'label' and 'instance' fields")));
    std::vector<int32_t> labels;
    for (int32_t id : *raw) labels.push_back(map->ClassOf(id));
    v1::LocalizeResponse response;
    if (const grpc::Status s = LocalizeCloud(*stub, *ref, *cloud, *overrides, {}, &response);
        !s.ok())
      return Fail(s);
    totals.push_back(
        response.timing().seconds().count("total") ? response.timing().seconds().at("total") : 0.0);
    // The views as the server renders them (the model's render options are the defaults).
    auto views = localize::Render(*cloud, localize::RenderOptions{}, true);
    if (!views.ok()) return Fail(views.status());
    std::vector<localize::ObjectBox> boxes;
    for (const auto& t : *truth) boxes.push_back(t.box);
    images += static_cast<int>(views->size());
    for (size_t v = 0; v < views->size(); ++v) {
      const auto truth_boxes =
          localize::TruthBoxes((*views)[v], labels, *instances, classes, boxes);
      for (size_t c = 0; c < n; ++c) {
        std::vector<cv::Rect> joint;
        for (const auto& d : response.detections())
          if (d.view() == v && d.object_class() == classes[c].name)
            joint.emplace_back(d.image_box().x(), d.image_box().y(), d.image_box().width(),
                               d.image_box().height());
        Score(joint, truth_boxes, static_cast<int>(c), &counts[c][0]);
        for (int m = 0; m < 2; ++m) {
          const auto& cascade =
              m == 0 ? localizer->classes[c].reflectance : localizer->classes[c].depth;
          auto found =
              localize::Detect(cascade, m == 0 ? (*views)[v].reflectance8 : (*views)[v].depth8,
                               localizer->options.detect);
          if (!found.ok()) return Fail(found.status());
          std::vector<cv::Rect> rects;
          for (const auto& d : *found) rects.push_back(d.box);
          Score(rects, truth_boxes, static_cast<int>(c), &counts[c][1 + m]);
        }
      }
    }
    for (const auto& d : response.detections()) {
      if (!d.localized()) continue;
      int c = -1;
      for (size_t k = 0; k < n; ++k)
        if (classes[k].name == d.object_class()) c = static_cast<int>(k);
      const Eigen::Isometry3d pose = ToIsometry(d.pose());
      const TruthObject* nearest = nullptr;
      double best = 0.5;
      for (const auto& t : *truth) {
        if (c < 0 || t.class_index != classes[c].label) continue;
        const double dist = (t.box.pose.translation() - pose.translation()).head<2>().norm();
        if (dist < best) best = dist, nearest = &t;
      }
      nlohmann::json p = {{"scan", cloud_path.string()},
                          {"class", d.object_class()},
                          {"d", d.d()},
                          {"fitness", d.quality()},
                          {"matched", nearest != nullptr}};
      bool correct = false;
      if (nearest) {
        const Eigen::Isometry3d e = nearest->box.pose.inverse() * pose;
        double rotation = Degrees(e.linear());
        // The simulated person is mirror-symmetric front to back.
        if (d.object_class() == "person")
          rotation = std::min(
              rotation,
              Degrees(e.linear() * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ())
                                       .toRotationMatrix()));
        p["translation_error"] = e.translation().norm();
        p["rotation_error_deg"] = rotation;
        correct = e.translation().norm() <= 0.02 && rotation <= 2;
        ++localized[c];
        within[c] += correct;
      }
      p["correct"] = correct;
      (correct ? d_correct : d_wrong).push_back(d.d());
      poses.push_back(p);
    }
  }
  const auto rate = [](const Counts& k) {
    return k.truth ? static_cast<double>(k.hits) / k.truth : 0.0;
  };
  nlohmann::json table = nlohmann::json::array();
  for (size_t c = 0; c < n; ++c)
    table.push_back({{"class", classes[c].name},
                     {"stages_reflectance", localizer->classes[c].reflectance.stages.size()},
                     {"stages_depth", localizer->classes[c].depth.stages.size()},
                     {"truth", counts[c][0].truth},
                     {"detection_rate", rate(counts[c][0])},
                     {"detection_rate_reflectance", rate(counts[c][1])},
                     {"detection_rate_depth", rate(counts[c][2])},
                     {"false_alarms", counts[c][0].false_alarms},
                     {"false_alarms_reflectance", counts[c][1].false_alarms},
                     {"false_alarms_depth", counts[c][2].false_alarms},
                     {"localized_matched", localized[c]},
                     {"within_2cm_2deg", within[c]}});
  std::vector<double> sorted = totals;
  std::sort(sorted.begin(), sorted.end());
  const nlohmann::json report = {{"model", FormatModelRef(*ref)},
                                 {"scans", o.data.size()},
                                 {"images", images},
                                 {"table", table},
                                 {"poses", poses},
                                 {"d_correct", Distribution(d_correct)},
                                 {"d_wrong", Distribution(d_wrong)},
                                 {"d_separation_auc", SeparationAuc(d_correct, d_wrong)},
                                 {"seconds_per_scan",
                                  {{"median", sorted.empty() ? 0 : sorted[sorted.size() / 2]},
                                   {"max", sorted.empty() ? 0 : sorted.back()}}}};
  if (o.json) {
    std::cout << report.dump(2) << std::endl;
    return kOk;
  }
  std::printf("model %s, %zu scans, %d images\n\n", FormatModelRef(*ref).c_str(), o.data.size(),
              images);
  std::printf("%-9s %7s %6s %-26s %-28s %s\n", "object", "stages", "truth",
              "detection (refl / depth)", "false alarms (refl / depth)", "poses <= 2 cm, 2 deg");
  for (size_t c = 0; c < n; ++c) {
    const std::string stages = absl::StrCat(localizer->classes[c].reflectance.stages.size(), "/",
                                            localizer->classes[c].depth.stages.size());
    std::printf("%-9s %7s %6d %.3f (%.3f / %.3f)      %3d (%d / %d)%16d of %d\n",
                classes[c].name.c_str(), stages.c_str(), counts[c][0].truth, rate(counts[c][0]),
                rate(counts[c][1]), rate(counts[c][2]), counts[c][0].false_alarms,
                counts[c][1].false_alarms, counts[c][2].false_alarms, within[c], localized[c]);
  }
  const auto summary = [](const nlohmann::json& j) {
    if (j["n"].get<int>() == 0) return std::string("none");
    return absl::StrCat(j["n"].get<int>(), ", median ", j["median"].get<double>() * 100,
                        " cm (p10 ", j["p10"].get<double>() * 100, ", p90 ",
                        j["p90"].get<double>() * 100, ")");
  };
  std::printf(
      "\nD of correct matches: %s\nD of wrong matches:   %s\nP(D correct < D wrong) = %.3f\n",
      summary(report["d_correct"]).c_str(), summary(report["d_wrong"]).c_str(),
      report["d_separation_auc"].get<double>());
  std::printf("time per scan (server): median %.0f ms, max %.0f ms\n",
              report["seconds_per_scan"]["median"].get<double>() * 1e3,
              report["seconds_per_scan"]["max"].get<double>() * 1e3);
  return kOk;
}

}  // namespace

void AddLocalizeCommand(CLI::App& app, const Globals& globals, Action& action) {
  auto o = std::make_shared<LocalizeOptions>();
  CLI::App* cmd =
      app.add_subcommand("localize", "Localize known objects in a laser scan (cascade model)");
  cmd->footer(
      "Sends the scan (x y z, reflectance or intensity, the laser pose as VIEWPOINT) to the "
      "Localize RPC and writes its detections as JSON to --out: class, view and image box, and "
      "for localized ones the pose (cloud <- object; translation, quaternion w x y z), the match "
      "quality D = mu + 3 sigma (metres), the ICP fitness and rms; prints one line per detection.");
  cmd->add_option("--model", o->model, "NAME or NAME:VERSION of a cascade model")->required();
  cmd->add_option("--in", o->in, "Scan file (.pcd, .ply, .3d)")->required();
  cmd->add_option("--out", o->out, "JSON file to write")->required();
  cmd->add_option("--classes", o->classes, "Only these classes, comma-separated");
  cmd->add_option("--option", o->options,
                  "Detection/matching override KEY=VALUE (repeatable; core/localize/params.h): "
                  "min_neighbors, scale_factor, yaw_starts, refined_starts, merge_distance, ...");
  cmd->callback(
      [&globals, o, &action] { action = [&globals, o] { return Localize(globals, *o); }; });
}

void AddEvalLocalizeCommand(CLI::App& eval, const Globals& globals, Action& action) {
  auto o = std::make_shared<EvalLocalizeOptions>();
  CLI::App* cmd = eval.add_subcommand("localize", "Score a cascade model (the paper's Table I)");
  cmd->footer(
      "Each --data item is a capture folder of percept sim localization (cloud.pcd and "
      "ground_truth.json) or its cloud.pcd. The server localizes every scan (merge_distance=0, so "
      "every view's detection counts); the scans are rendered here as the server renders them, "
      "truth boxes come from the label and instance fields. Table I per class: joint detection "
      "rate and false alarms (IoU >= 0.4), and each cascade alone (run here on the exported "
      "model); poses of localized detections against the nearest object of their class (within "
      "2 cm and 2 deg counts as correct); D of correct and wrong matches; time per scan. --json: "
      "one JSON object.");
  cmd->add_option("--model", o->model, "NAME or NAME:VERSION of a cascade model")->required();
  cmd->add_option("--data", o->data, "Capture folders or their cloud.pcd")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--option", o->options, "Detection/matching override KEY=VALUE (repeatable)");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback(
      [&globals, o, &action] { action = [&globals, o] { return EvalLocalize(globals, *o); }; });
}

}  // namespace percept::cli
