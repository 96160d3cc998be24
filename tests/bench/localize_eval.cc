// percept_localize_eval: the cascade paper's Table I and pose accuracy on
// simulated laser scans (core/sim localization family: chairs, Kurt3D-like
// and Volksbot-like robots and people at random poses, a tilting laser with
// reflectance). Prints one JSON object on stdout (for
// docs/benchmarks/localize.sh) and the tables on stderr.
//
//   percept_localize_eval [--train N] [--test M] [--features K] [--splits S]
//                         [--stages S] [--threads T] [--save DIR] [--load DIR]
//                         [--min-neighbors N] [--joint-per-window 0|1] [--test-seed S]
//                         [--grouping opencv|area|mode] [--joint-similar 0|1] [--dense 0|1]
//                         [--max-stages K]
//                         [--min-hit-rate R] [--scale-factor F] [--diagnose 1|2]
//                         [--verify-min-fitness F] [--verify-max-free-space S]
//
// --grouping, --joint-similar, --dense, --max-stages, --scale-factor: DetectOptions (detect.h).
// --min-hit-rate: per training stage. --diagnose: per truth box of the
// test views, the best IoU of each detector's output and, per cascade, the
// most stages a pyramid window overlapping it by IoU >= 0.4 passes (and
// how many pass all), and the stages its own patch passes (2: the boxes).
//
// --pose-diagnose 1: per truth box on stderr, the ray-cast points (of the
// box, of its instance, chosen) and the fine fit's score terms from the
// chosen pose and from the true pose (a better score from the truth: the
// search missed it; a worse one: the score prefers the wrong pose).
// --fine-upright, --fine-keep-height, --coarse-keep-height: IcpOptions.
// --polish-turns, --polish-shift, --polish-rounds, --polish-iterations,
// --free-space-margin, --free-space-window: LocalizeOptions (localizer.h).
//
// --test-seed moves the test scans to seeds S.. (a validation split, e.g.
// 2001, to choose detection options without looking at the test scans).
//
// --save writes the trained cascades as OpenCV cascade XML (DIR/<class>_
// <depth|reflectance>.xml); --load reads them instead of training.
//
// Training scans: seeds 1001..1000+N (chairs 3, kurts 2, volksbots 2,
// people 2 each); test scans: seeds 1..M (the family's defaults: 3 chairs, 1
// kurt, 1 volksbot, 2 people). Each scan renders four 60-degree views
// (render.h). Positives: the valid truth boxes of the training views (and
// their mirror images); negatives: the training views with the class's
// instances excluded. Point models: the training scans' object points in
// their objects' frames (ground-truth poses), voxel-averaged.
//
// Table I per class: detections (the pipeline's: the joint detections
// that pass the localizer's verification; the cascades' AND before it; and
// each cascade alone) per test view against the valid truth boxes (IoU >= 0.4 is a hit; several
// hits of one box count once); a detection that hits nothing but overlaps an instance of the class
// by IoU >= 0.2 (a valid box, or one not valid: occluded, cut by the border, smaller than the base
// window) is neither a hit nor a false alarm; the rest are false alarms. Per object: an instance
// with a valid box in at least one view of its scan counts once and is found when some view's
// detections hit it (the paper renders several views "to avoid the
// reduction of the hit rate"). Pose errors: each localized joint detection
// against the nearest ground-truth object of its class.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <numbers>
#include <set>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "absl/strings/str_format.h"
#include "core/localize/localizer.h"
#include "core/localize/opencv_xml.h"
#include "core/sim/simulate.h"

namespace percept::localize {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Scan {
  sim::Simulation sim;
  std::vector<RenderedView> views;
  std::vector<std::vector<TruthBox>> truth;  // Per view.
  cloud::Points points;
};

absl::StatusOr<Scan> MakeScan(uint64_t seed, bool train, bool fixed_sizes,
                              const std::vector<ObjectClass>& classes,
                              const RenderOptions& render) {
  sim::SimRequest req;
  req.family = "localization";
  req.sensor = "laser";
  req.seed = seed;
  if (train) req.params = {{"chairs", "3"}, {"kurts", "2"}, {"volksbots", "2"}, {"people", "2"}};
  if (fixed_sizes) req.params.push_back({"fixed_sizes", "1"});
  auto s = sim::Simulate(req);
  if (!s.ok()) return s.status();
  Scan scan;
  scan.sim = std::move(*s);
  const cloud::PointCloud& c = scan.sim.output.cloud;
  auto views = Render(c, render, true);
  if (!views.ok()) return views.status();
  scan.views = std::move(*views);
  auto labels = cloud::ReadIntField(c, "label");
  auto instances = cloud::ReadIntField(c, "instance");
  auto points = cloud::ReadPoints(c);
  if (!labels.ok() || !instances.ok() || !points.ok())
    return absl::InternalError("sim cloud lacks fields");
  scan.points = std::move(*points);
  std::vector<ObjectBox> boxes;
  for (const sim::Object& o : scan.sim.scene.objects)
    boxes.push_back({o.instance, o.pose, o.box_center, o.box_size});
  for (const RenderedView& v : scan.views)
    scan.truth.push_back(TruthBoxes(v, *labels, *instances, classes, boxes));
  return scan;
}

struct Counts {
  int truth = 0, hits = 0, false_alarms = 0;
  // Per object of the scan (the instances with a valid box in some view):
  // found in at least one view.
  int objects = 0, objects_found = 0;
};

constexpr int kFalseAlarm = -1, kNeutral = -2;

// What a detection of class c is: the index of the valid truth box it hits
// (IoU >= 0.4, the best), kNeutral (it overlaps an instance of the class by
// IoU >= 0.2) or kFalseAlarm.
int Outcome(const cv::Rect& box, const std::vector<TruthBox>& truth, int c) {
  int best = kFalseAlarm;
  double best_iou = 0, any_overlap = 0;
  for (size_t t = 0; t < truth.size(); ++t) {
    if (truth[t].class_index != c) continue;
    const double iou = Overlap(box, truth[t].box);
    any_overlap = std::max(any_overlap, iou);
    if (truth[t].valid && iou >= 0.4 && iou > best_iou) best = static_cast<int>(t), best_iou = iou;
  }
  return best == kFalseAlarm && any_overlap >= 0.2 ? kNeutral : best;
}

// Scores detections of class c in one view; the instances hit go to `hit_instances`.
void Score(const std::vector<Detection>& found, const std::vector<TruthBox>& truth, int c,
           Counts* counts, std::set<int32_t>* hit_instances) {
  std::vector<bool> hit(truth.size(), false);
  for (size_t t = 0; t < truth.size(); ++t)
    counts->truth += truth[t].class_index == c && truth[t].valid;
  for (const Detection& d : found) {
    const int outcome = Outcome(d.box, truth, c);
    if (outcome >= 0) hit[outcome] = true;
    counts->false_alarms += outcome == kFalseAlarm;
  }
  for (size_t t = 0; t < truth.size(); ++t) {
    counts->hits += hit[t];
    if (hit[t]) hit_instances->insert(truth[t].instance);
  }
}

// --diagnose: why a valid truth box is missed. Per cascade, the most
// stages any window of the detector's pyramid reaches among the windows
// overlapping the box by IoU >= 0.4 (the detector's positions and steps),
// and whether the box's own patch (resized as a training positive) passes.
struct MissProbe {
  int best_stages = 0;      // Max over windows with IoU >= 0.4.
  int windows_passing = 0;  // Such windows accepted by the whole cascade.
  int patch_stages = 0;     // Stages the truth box's patch passes.
};

MissProbe ProbeBox(const Cascade& cascade, const cv::Mat& image, const cv::Rect& box,
                   double scale_factor) {
  MissProbe p;
  const cv::Mat patch = Patch(image, box, cascade.width, cascade.height);
  p.patch_stages = cascade.Passes(IntegralImages::Of(patch), 0, 0);
  for (double factor = 1;; factor *= scale_factor) {
    const float f = static_cast<float>(factor);
    const cv::Size window(cvRound(cascade.width * factor), cvRound(cascade.height * factor));
    if (window.width > image.cols || window.height > image.rows) break;
    const cv::Size size(cvRound(image.cols / f), cvRound(image.rows / f));
    if (size.width < cascade.width + 1 || size.height < cascade.height + 1) break;
    const double ratio = static_cast<double>(window.area()) / box.area();
    if (ratio < 0.4 || ratio > 2.5) continue;
    cv::Mat scaled;
    if (size == image.size()) {
      scaled = image;
    } else {
      cv::resize(image, scaled, size, 0, 0, cv::INTER_LINEAR_EXACT);
    }
    const IntegralImages ii = IntegralImages::Of(scaled);
    const int step = f >= 2 ? 1 : 2;  // OpenCV's, whatever --dense.
    for (int y = 0; y + cascade.height < size.height + 1; y += step)
      for (int x = 0; x + cascade.width < size.width + 1; x += step) {
        const cv::Rect w(cvRound(x * f), cvRound(y * f), window.width, window.height);
        if (Overlap(w, box) < 0.4) continue;
        const int s = cascade.Passes(ii, x, y);
        p.best_stages = std::max(p.best_stages, s);
        p.windows_passing += s == static_cast<int>(cascade.stages.size());
      }
  }
  return p;
}

double BestOverlap(const std::vector<Detection>& found, const cv::Rect& box) {
  double best = 0;
  for (const Detection& d : found) best = std::max(best, Overlap(d.box, box));
  return best;
}

double RotationDeg(const Eigen::Matrix3d& r) {
  return Eigen::AngleAxisd(r).angle() * 180 / std::numbers::pi;
}

int Run(int argc, char** argv) {
  int train_scans = 100, test_scans = 20, features = 6000, splits = 2, stages = 20, threads = 2;
  std::string save, load;
  // Grouping threshold chosen on the validation scans 2001-2010 (with
  // --test-seed 2001 --test 10): 1 gave joint rates 0.81 / 0.89 / 0.75 /
  // 0.86 at 2 / 0 / 1 / 0 false alarms, 2 gave 0.78 / 0.89 / 0.75 / 0.81 at
  // 1 / 0 / 1 / 0, 3 gave 0.75 / 0.89 / 0.75 / 0.76 at 0 / 0 / 0 / 0.
  int min_neighbors = 1, test_seed = 1;
  bool joint_per_window = false, fixed_sizes = true, surface_models = true;
  int diagnose = 0;
  bool pose_diagnose = false;
  double min_hit_rate = TrainOptions{}.min_hit_rate;
  std::string grouping = "opencv";
  LocalizeOptions lo;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (a == "--save")
      save = argv[i + 1];
    else if (a == "--load")
      load = argv[i + 1];
    else if (a == "--train")
      train_scans = v;
    else if (a == "--test")
      test_scans = v;
    else if (a == "--features")
      features = v;
    else if (a == "--splits")
      splits = v;
    else if (a == "--stages")
      stages = v;
    else if (a == "--threads")
      threads = v;
    else if (a == "--min-neighbors")
      min_neighbors = v;
    else if (a == "--joint-per-window")
      joint_per_window = v != 0;
    else if (a == "--grouping")
      grouping = std::string(argv[i + 1]);
    else if (a == "--scale-factor")
      lo.detect.scale_factor = std::atof(argv[i + 1]);
    else if (a == "--verify-min-fitness")
      lo.verify_min_fitness = std::atof(argv[i + 1]);
    else if (a == "--verify-max-free-space")
      lo.verify_max_free_space = std::atof(argv[i + 1]);
    else if (a == "--dense")
      lo.detect.dense = v != 0;
    else if (a == "--joint-similar")
      lo.detect.joint_similar = v != 0;
    else if (a == "--min-hit-rate")
      min_hit_rate = std::atof(argv[i + 1]);
    else if (a == "--max-stages")
      lo.detect.max_stages = v;
    else if (a == "--diagnose")
      diagnose = v;
    else if (a == "--pose-diagnose")
      pose_diagnose = v != 0;
    else if (a == "--test-seed")
      test_seed = v;
    else if (a == "--fixed-sizes")
      fixed_sizes = v != 0;
    else if (a == "--models")
      surface_models = std::string(argv[i + 1]) == "surface";
    else if (a == "--layer-gap")
      lo.layer_gap = std::atof(argv[i + 1]);
    else if (a == "--free-space-weight")
      lo.free_space_weight = std::atof(argv[i + 1]);
    else if (a == "--start-at-visible")
      lo.start_at_visible = v != 0;
    else if (a == "--yaw-starts")
      lo.yaw_starts = v;
    else if (a == "--refined-starts")
      lo.refined_starts = v;
    else if (a == "--fine-min-distance")
      lo.fine.min_distance = std::atof(argv[i + 1]);
    else if (a == "--fine-upright")
      lo.fine.upright = v != 0;
    else if (a == "--retry-layers")
      lo.retry_layers = v;
    else if (a == "--retry-score")
      lo.retry_score = std::atof(argv[i + 1]);
    else if (a == "--fine-keep-height")
      lo.fine.keep_height = v != 0;
    else if (a == "--coarse-keep-height")
      lo.coarse.keep_height = v != 0;
    else if (a == "--point-to-plane")
      lo.fine.point_to_plane = v != 0;
    else if (a == "--fine-iterations")
      lo.fine.iterations = v;
    else if (a == "--coarse-survivors")
      lo.coarse_survivors = v;
    else if (a == "--coarse-prune-after")
      lo.coarse_prune_after = v;
    else if (a == "--coarse-iterations")
      lo.coarse.iterations = v;
    else if (a == "--coarse-tolerance")
      lo.coarse.tolerance = std::atof(argv[i + 1]);
    else if (a == "--fine-tolerance")
      lo.fine.tolerance = std::atof(argv[i + 1]);
    else if (a == "--free-space-margin")
      lo.free_space_margin = std::atof(argv[i + 1]);
    else if (a == "--free-space-window")
      lo.free_space_window = std::atoi(argv[i + 1]);
    else if (a == "--polish-turns")
      lo.polish_turns = v;
    else if (a == "--polish-shift")
      lo.polish_shift = std::atof(argv[i + 1]);
    else if (a == "--polish-iterations")
      lo.polish_iterations = v;
    else if (a == "--polish-rounds")
      lo.polish_rounds = v;
    else if (a == "--coarse-points")
      lo.coarse_points = v;
    else if (a == "--gas-t-max")
      lo.gas.t_max = v;
    else if (a == "--joint-rows-only")
      lo.detect.joint_rows_only = v != 0;
    else if (a == "--same-object-share")
      lo.same_object_share = std::atof(argv[i + 1]);
    else {
      std::cerr << "unknown option " << a << "\n";
      return 2;
    }
  }
  const std::vector<ObjectClass> classes = DefaultClasses();
  const RenderOptions render;
  nlohmann::json out;
  // --- training data
  auto t0 = Clock::now();
  std::vector<std::array<std::vector<cv::Mat>, 2>> positives(classes.size());
  std::vector<std::array<std::vector<NegativeImage>, 2>> negatives(classes.size());
  std::vector<cloud::Points> model_points(classes.size());
  for (int s = 0; s < train_scans; ++s) {
    auto scan = MakeScan(1001 + s, true, fixed_sizes, classes, render);
    if (!scan.ok()) {
      std::cerr << scan.status() << "\n";
      return 1;
    }
    for (size_t v = 0; v < scan->views.size(); ++v) {
      const RenderedView& view = scan->views[v];
      for (size_t c = 0; c < classes.size(); ++c) {
        std::vector<cv::Rect> exclude;
        for (const TruthBox& t : scan->truth[v]) {
          if (t.class_index != static_cast<int>(c)) continue;
          const cv::Rect grown(t.box.x - t.box.width / 4, t.box.y - t.box.height / 4,
                               t.box.width * 3 / 2, t.box.height * 3 / 2);
          exclude.push_back(grown);
          if (!t.valid) continue;
          for (int m = 0; m < 2; ++m) {
            const cv::Mat patch = Patch(m == 0 ? view.depth8 : view.reflectance8, t.box,
                                        classes[c].width, classes[c].height);
            cv::Mat mirrored;
            cv::flip(patch, mirrored, 1);
            positives[c][m].push_back(patch);
            positives[c][m].push_back(mirrored);
          }
        }
        negatives[c][0].push_back({view.depth8, exclude});
        negatives[c][1].push_back({view.reflectance8, exclude});
      }
    }
    if (surface_models) {
      for (const sim::Object& o : scan->sim.scene.objects)
        for (size_t c = 0; c < classes.size(); ++c)
          if (classes[c].label == o.label && model_points[c].empty())
            model_points[c] = sim::SampleObjectSurface(scan->sim.scene, o.instance, 0.005);
      continue;
    }
    auto labels = cloud::ReadIntField(scan->sim.output.cloud, "label");
    auto instances = cloud::ReadIntField(scan->sim.output.cloud, "instance");
    for (size_t i = 0; i < scan->points.size(); ++i) {
      if (!scan->points[i].allFinite()) continue;
      const sim::Object* o = scan->sim.scene.FindObject((*instances)[i]);
      // Mixed pixels carry the instance too: the model keeps the points in the box.
      if (!o || !o->Contains(scan->points[i].cast<double>(), 0.02)) continue;
      for (size_t c = 0; c < classes.size(); ++c)
        if (classes[c].label == o->label)
          model_points[c].push_back(
              (o->pose.inverse() * scan->points[i].cast<double>()).cast<float>());
    }
  }
  out["train_scans"] = train_scans;
  out["data_seconds"] = Since(t0);
  // --- training
  std::vector<ClassModel> models;
  nlohmann::json training = nlohmann::json::array();
  double train_seconds = 0;
  for (size_t c = 0; c < classes.size(); ++c) {
    ClassModel model;
    model.object = classes[c];
    for (int m = 0; m < 2; ++m) {
      TrainOptions o;
      o.width = classes[c].width;
      o.height = classes[c].height;
      o.features_per_stage = features;
      o.splits = splits;
      o.max_stages = stages;
      o.min_hit_rate = min_hit_rate;
      o.threads = threads;
      o.seed = 17 + c * 2 + m;
      TrainReport report;
      JobContext job;
      const std::string name = classes[c].name + (m == 0 ? "/depth" : "/reflectance");
      const std::string file = classes[c].name + (m == 0 ? "_depth.xml" : "_reflectance.xml");
      if (!load.empty()) {
        auto cascade = ReadOpenCvCascade(load + "/" + file);
        if (!cascade.ok()) {
          std::cerr << cascade.status() << "\n";
          return 1;
        }
        cascade->name = name;
        (m == 0 ? model.depth : model.reflectance) = std::move(*cascade);
        continue;
      }
      job.progress = [&](std::string_view, double, std::string_view msg) {
        std::cerr << name << " " << msg << "\n";
      };
      auto cascade = TrainCascade(positives[c][m], negatives[c][m], o, job, &report);
      if (!cascade.ok()) {
        std::cerr << name << ": " << cascade.status() << "\n";
        return 1;
      }
      cascade->name = name;
      if (!save.empty()) {
        std::filesystem::create_directories(save);
        if (absl::Status w = WriteOpenCvCascade(*cascade, save + "/" + file); !w.ok())
          std::cerr << w << "\n";
      }
      train_seconds += report.seconds;
      nlohmann::json j = {{"cascade", name},
                          {"positives", report.positives},
                          {"features_total", report.features_total},
                          {"stop", report.stop_reason},
                          {"seconds", report.seconds}};
      for (const StageReport& s : report.stages)
        j["stages"].push_back({{"trees", s.trees},
                               {"hit_rate", s.hit_rate},
                               {"false_alarm", s.false_alarm},
                               {"negatives", s.negatives},
                               {"cascade_false_alarm", s.cascade_false_alarm},
                               {"seconds", s.seconds},
                               {"bootstrap_seconds", s.bootstrap_seconds}});
      training.push_back(j);
      (m == 0 ? model.depth : model.reflectance) = std::move(*cascade);
    }
    model.points = model_points[c];
    if (absl::Status s = Prepare(&model, NeuralGasOptions{}, surface_models ? 0.01 : 0.015);
        !s.ok()) {
      std::cerr << s << "\n";
      return 1;
    }
    models.push_back(std::move(model));
  }
  out["training"] = training;
  out["train_seconds"] = train_seconds;
  // --- test
  lo.floor_height = 0;
  out["fixed_sizes"] = fixed_sizes;
  out["models"] = surface_models ? "surface" : "scans";
  if (absl::Status s = lo.Validate(); !s.ok()) {
    std::cerr << s << "\n";
    return 2;
  }
  lo.detect.min_neighbors = min_neighbors;
  lo.detect.joint_per_window = joint_per_window;
  lo.detect.grouping = grouping == "area"   ? Grouping::kArea
                       : grouping == "mode" ? Grouping::kMode
                                            : Grouping::kOpenCv;
  out["grouping"] = grouping;
  out["max_stages"] = lo.detect.max_stages;
  out["joint_similar"] = lo.detect.joint_similar;
  out["dense"] = lo.detect.dense;
  out["verify_min_fitness"] = lo.verify_min_fitness;
  out["verify_max_free_space"] = lo.verify_max_free_space;
  out["polish"] = {{"turns", lo.polish_turns},
                   {"shift", lo.polish_shift},
                   {"rounds", lo.polish_rounds},
                   {"iterations", lo.polish_iterations}};
  out["scale_factor"] = lo.detect.scale_factor;
  out["min_neighbors"] = min_neighbors;
  out["joint_per_window"] = joint_per_window;
  // The pipeline's (verified joint detections), depth, reflectance, the cascades' AND.
  std::vector<std::array<Counts, 4>> counts(classes.size());
  nlohmann::json poses = nlohmann::json::array(), oracle = nlohmann::json::array();
  // The pipeline's verified detections per view and how Table I scores them.
  nlohmann::json detections = nlohmann::json::array();
  std::vector<double> totals;
  LocalizeTimings sum;
  int images = 0;
  std::vector<cv::Mat> depth_images;  // For the detector comparison.
  for (int s = 0; s < test_scans; ++s) {
    auto scan = MakeScan(test_seed + s, false, fixed_sizes, classes, render);
    if (!scan.ok()) return 1;
    for (const RenderedView& v : scan->views) depth_images.push_back(v.depth8);
    images += static_cast<int>(scan->views.size());
    // Per class and cascade (joint, depth, reflectance): the instances hit in some view.
    std::vector<std::array<std::set<int32_t>, 4>> hit_instances(classes.size());
    for (size_t v = 0; v < scan->views.size(); ++v)
      for (size_t c = 0; c < classes.size(); ++c) {
        const RenderedView& view = scan->views[v];
        auto joint = DetectJoint(models[c].depth, view.depth8, models[c].reflectance,
                                 view.reflectance8, lo.detect);
        auto depth = Detect(models[c].depth, view.depth8, lo.detect);
        auto refl = Detect(models[c].reflectance, view.reflectance8, lo.detect);
        Score(*joint, scan->truth[v], static_cast<int>(c), &counts[c][3], &hit_instances[c][3]);
        Score(*depth, scan->truth[v], static_cast<int>(c), &counts[c][1], &hit_instances[c][1]);
        Score(*refl, scan->truth[v], static_cast<int>(c), &counts[c][2], &hit_instances[c][2]);
        if (!diagnose) continue;
        DetectOptions per_window = lo.detect;
        per_window.joint_per_window = true;
        auto windowed = DetectJoint(models[c].depth, view.depth8, models[c].reflectance,
                                    view.reflectance8, per_window);
        per_window.min_neighbors = 0;
        auto raw = DetectJoint(models[c].depth, view.depth8, models[c].reflectance,
                               view.reflectance8, per_window);
        for (const TruthBox& t : scan->truth[v]) {
          if (t.class_index != static_cast<int>(c)) continue;
          const MissProbe pd =
              ProbeBox(models[c].depth, view.depth8, t.box, lo.detect.scale_factor);
          const MissProbe pr =
              ProbeBox(models[c].reflectance, view.reflectance8, t.box, lo.detect.scale_factor);
          std::fprintf(stderr,
                       "diag scan %d view %zu %-8s %s box %dx%d px %d | joint %.2f win %.2f "
                       "raw %.2f depth %.2f refl %.2f | depth best %d/%zu win %d patch %d | refl "
                       "best %d/%zu win %d patch %d\n",
                       test_seed + s, v, classes[c].name.c_str(), t.valid ? "valid" : "other",
                       t.box.width, t.box.height, t.pixels, BestOverlap(*joint, t.box),
                       BestOverlap(*windowed, t.box), BestOverlap(*raw, t.box),
                       BestOverlap(*depth, t.box), BestOverlap(*refl, t.box), pd.best_stages,
                       models[c].depth.stages.size(), pd.windows_passing, pd.patch_stages,
                       pr.best_stages, models[c].reflectance.stages.size(), pr.windows_passing,
                       pr.patch_stages);
          if (diagnose < 2 || !t.valid) continue;
          const auto show = [&](const char* what, const std::vector<Detection>& found) {
            for (const Detection& d : found)
              if (Overlap(d.box, t.box) > 0.1)
                std::fprintf(stderr, "    %s %d,%d %dx%d n %d iou %.2f\n", what, d.box.x, d.box.y,
                             d.box.width, d.box.height, d.neighbors, Overlap(d.box, t.box));
          };
          std::fprintf(stderr, "    truth %d,%d %dx%d\n", t.box.x, t.box.y, t.box.width,
                       t.box.height);
          show("joint", *joint);
          show("window", *windowed);
          show("depth", *depth);
          show("refl", *refl);
          show("raw", *raw);
        }
      }
    // Localization from the truth boxes alone (no detector): the pose
    // accuracy the matching reaches.
    for (size_t v = 0; v < scan->views.size(); ++v)
      for (const TruthBox& t : scan->truth[v]) {
        if (!t.valid) continue;
        Localized l;
        l.box = t.box;
        LocalizeTimings ignored;
        if (!LocalizeBox(models[t.class_index], scan->points, scan->views[v], lo, {}, &l, &ignored)
                 .ok() ||
            !l.localized)
          continue;
        const sim::Object* o = scan->sim.scene.FindObject(t.instance);
        const Eigen::Isometry3d e = o->pose.inverse() * l.pose;
        const Eigen::Matrix3d half =
            Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const double symmetric =
            t.label == 13 ? std::min(RotationDeg(e.linear()), RotationDeg(e.linear() * half))
                          : RotationDeg(e.linear());
        if (pose_diagnose) {
          cloud::Points data;
          for (int i : l.indices) data.push_back(scan->points[i]);
          const ClassModel& m = models[t.class_index];
          const auto fit = [&](const Eigen::Isometry3d& from, const char* what) {
            auto r = Icp(data, *m.target, from.inverse(), lo.fine);
            if (!r.ok()) return;
            const Eigen::Isometry3d pose = r->pose.inverse();
            const FreeSpace f = FreeSpaceCheck(m.points, pose, scan->views[v], lo.free_space_margin,
                                               lo.free_space_window, m.normals);
            const double lim = lo.fine.min_distance;
            const double dist = r->fitness * r->rms + (1 - r->fitness) * lim;
            const Eigen::Isometry3d e = o->pose.inverse() * pose;
            std::fprintf(stderr,
                         "  %s: err t %.1f cm r %.1f | fit %.3f rms %.2f cm dist %.2f cm fs %.3f "
                         "(sup %.0f vio %.0f) score %.3f cm\n",
                         what, e.translation().norm() * 100, RotationDeg(e.linear()), r->fitness,
                         r->rms * 100, dist * 100, f.share(), f.supported, f.violating,
                         (dist + lo.free_space_weight * lim * f.share()) * 100);
          };
          const auto inst = *cloud::ReadIntField(scan->sim.output.cloud, "instance");
          const Eigen::Vector3d eye = scan->views[v].world_from_camera.translation();
          int own = 0, in_box = 0, own_in_box = 0;
          double own_range = 0, data_range = 0;
          for (int i : l.indices) {
            own += inst[i] == t.instance;
            data_range += (scan->points[i].cast<double>() - eye).norm() / l.indices.size();
          }
          for (int i : PointsInBox(scan->points, scan->views[v], t.box, 0)) {
            if (scan->points[i].z() < 0.03) continue;
            ++in_box;
            if (inst[i] == t.instance) {
              ++own_in_box;
              own_range += (scan->points[i].cast<double>() - eye).norm();
            }
          }
          std::fprintf(stderr,
                       "rcdiag box %dx%d pixels %d in_box %d own_in_box %d (range %.2f) data %zu "
                       "own %d (range %.2f)\n",
                       t.box.width, t.box.height, t.pixels, in_box, own_in_box,
                       own_in_box ? own_range / own_in_box : 0.0, l.indices.size(), own,
                       data_range);
          const Eigen::Isometry3d e0 = o->pose.inverse() * l.pose;
          std::fprintf(stderr,
                       "posediag scan %d view %zu %s points %d t %.1f cm r %.1f deg xyz %.1f %.1f "
                       "%.1f\n",
                       test_seed + s, v, classes[t.class_index].name.c_str(), l.points,
                       e0.translation().norm() * 100, RotationDeg(e0.linear()),
                       e0.translation().x() * 100, e0.translation().y() * 100,
                       e0.translation().z() * 100);
          fit(l.pose, "chosen");
          fit(o->pose, "truth ");
        }
        oracle.push_back({{"class", classes[t.class_index].name},
                          {"translation_error", e.translation().norm()},
                          {"rotation_error_deg", RotationDeg(e.linear())},
                          {"rotation_error_symmetric_deg", symmetric},
                          {"d", l.d},
                          {"free_space", l.free_space},
                          {"points", l.points}});
      }
    auto result = Localize(models, scan->sim.output.cloud, lo);
    if (!result.ok()) {
      std::cerr << result.status() << "\n";
      return 1;
    }
    totals.push_back(result->timings.total_ms);
    sum.render_ms += result->timings.render_ms;
    sum.detect_ms += result->timings.detect_ms;
    sum.raycast_ms += result->timings.raycast_ms;
    sum.match_ms += result->timings.match_ms;
    sum.evaluate_ms += result->timings.evaluate_ms;
    for (size_t v = 0; v < scan->views.size(); ++v)
      for (size_t c = 0; c < classes.size(); ++c) {
        std::vector<Detection> verified;
        for (const Localized& l : result->detections) {
          if (l.view != static_cast<int>(v) || l.label != classes[c].label) continue;
          verified.push_back({l.box, l.neighbors});
          const int outcome = Outcome(l.box, scan->truth[v], static_cast<int>(c));
          detections.push_back({{"scan", test_seed + s},
                                {"view", v},
                                {"class", classes[c].name},
                                {"outcome", outcome == kFalseAlarm ? "false alarm"
                                            : outcome == kNeutral  ? "neutral"
                                                                   : "hit"},
                                {"truth", outcome},
                                {"localized", l.localized},
                                {"fitness", l.fitness},
                                {"free_space", l.free_space},
                                {"d", l.d},
                                {"neighbors", l.neighbors},
                                {"box", {l.box.x, l.box.y, l.box.width, l.box.height}}});
        }
        Score(verified, scan->truth[v], static_cast<int>(c), &counts[c][0], &hit_instances[c][0]);
      }
    for (size_t c = 0; c < classes.size(); ++c) {
      std::set<int32_t> objects;
      for (const auto& view_truth : scan->truth)
        for (const TruthBox& t : view_truth)
          if (t.valid && t.class_index == static_cast<int>(c)) objects.insert(t.instance);
      for (int k = 0; k < 4; ++k) {
        counts[c][k].objects += static_cast<int>(objects.size());
        counts[c][k].objects_found += static_cast<int>(hit_instances[c][k].size());
      }
    }
    for (const Localized& l : result->objects) {
      if (!l.localized) continue;
      const sim::Object* nearest = nullptr;
      double best = 0.5;
      for (const sim::Object& o : scan->sim.scene.objects) {
        if (o.label != l.label) continue;
        const double dist = (o.pose.translation() - l.pose.translation()).head<2>().norm();
        if (dist < best) best = dist, nearest = &o;
      }
      nlohmann::json p = {
          {"scan", test_seed + s},     {"class", l.name},    {"d", l.d},
          {"fitness", l.fitness},      {"points", l.points}, {"matched", nearest != nullptr},
          {"free_space", l.free_space}};
      if (nearest) {
        const Eigen::Isometry3d e = nearest->pose.inverse() * l.pose;
        p["translation_error"] = e.translation().norm();
        p["translation_error_xyz"] = {e.translation().x(), e.translation().y(),
                                      e.translation().z()};
        p["rotation_error_deg"] = RotationDeg(e.linear());
        // The simulated body is mirror-symmetric front to back: its error
        // modulo the half turn about z.
        const Eigen::Matrix3d flip =
            Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        p["rotation_error_symmetric_deg"] =
            l.label == 13 ? std::min(RotationDeg(e.linear()), RotationDeg(e.linear() * flip))
                          : RotationDeg(e.linear());
      }
      poses.push_back(p);
    }
  }
  out["test_scans"] = test_scans;
  out["test_images"] = images;
  nlohmann::json table = nlohmann::json::array();
  std::fprintf(stderr, "\nTable I: %d test images from %d scans\n", images, test_scans);
  std::fprintf(stderr, "%-9s %7s %6s %-26s %-22s %s\n", "object", "stages", "truth",
               "detection (refl / depth)", "false alarms (refl / depth)",
               "per object: found in some view (refl / depth) | cascades' AND");
  for (size_t c = 0; c < classes.size(); ++c) {
    const auto rate = [](const Counts& k) {
      return k.truth ? static_cast<double>(k.hits) / k.truth : 0.0;
    };
    const auto object_rate = [](const Counts& k) {
      return k.objects ? static_cast<double>(k.objects_found) / k.objects : 0.0;
    };
    const auto used = [&](const Cascade& cascade) {
      const int n = static_cast<int>(cascade.stages.size());
      return lo.detect.max_stages > 0 ? std::min(n, lo.detect.max_stages) : n;
    };
    const std::string st =
        absl::StrFormat("%d/%d", used(models[c].reflectance), used(models[c].depth));
    std::fprintf(stderr,
                 "%-9s %7s %6d %.3f (%.3f / %.3f)      %d (%d / %d)            %d/%d = %.3f "
                 "(%.3f / %.3f) | %.3f, %d\n",
                 classes[c].name.c_str(), st.c_str(), counts[c][0].truth, rate(counts[c][0]),
                 rate(counts[c][2]), rate(counts[c][1]), counts[c][0].false_alarms,
                 counts[c][2].false_alarms, counts[c][1].false_alarms, counts[c][0].objects_found,
                 counts[c][0].objects, object_rate(counts[c][0]), object_rate(counts[c][2]),
                 object_rate(counts[c][1]), rate(counts[c][3]), counts[c][3].false_alarms);
    table.push_back({{"class", classes[c].name},
                     {"stages_reflectance", used(models[c].reflectance)},
                     {"stages_depth", used(models[c].depth)},
                     {"objects", counts[c][0].objects},
                     {"objects_found", counts[c][0].objects_found},
                     {"object_detection_rate", object_rate(counts[c][0])},
                     {"object_detection_rate_reflectance", object_rate(counts[c][2])},
                     {"object_detection_rate_depth", object_rate(counts[c][1])},
                     {"truth", counts[c][0].truth},
                     {"detection_rate", rate(counts[c][0])},
                     {"detection_rate_reflectance", rate(counts[c][2])},
                     {"detection_rate_depth", rate(counts[c][1])},
                     {"false_alarms", counts[c][0].false_alarms},
                     {"false_alarms_reflectance", counts[c][2].false_alarms},
                     {"false_alarms_depth", counts[c][1].false_alarms},
                     {"detection_rate_cascades", rate(counts[c][3])},
                     {"false_alarms_cascades", counts[c][3].false_alarms}});
  }
  out["table"] = table;
  out["poses"] = poses;
  out["truth_box_poses"] = oracle;
  out["detections"] = detections;
  std::sort(totals.begin(), totals.end());
  const double n = std::max<size_t>(1, totals.size());
  out["timing_ms"] = {{"render", sum.render_ms / n},
                      {"detect", sum.detect_ms / n},
                      {"raycast", sum.raycast_ms / n},
                      {"match", sum.match_ms / n},
                      {"evaluate", sum.evaluate_ms / n},
                      {"median_total", totals.empty() ? 0 : totals[totals.size() / 2]},
                      {"max_total", totals.empty() ? 0 : totals.back()}};
  // Our detector against cv::CascadeClassifier running the same (exported)
  // cascade on the same depth images, both with their default threading.
  nlohmann::json versus = nlohmann::json::array();
  for (size_t c = 0; c < classes.size(); ++c) {
    const std::string path =
        (std::filesystem::temp_directory_path() / ("percept_eval_" + classes[c].name + ".xml"))
            .string();
    if (!WriteOpenCvCascade(models[c].depth, path).ok()) continue;
    cv::CascadeClassifier theirs;
    if (!theirs.load(path)) continue;
    size_t same = 0, ours_total = 0, theirs_total = 0;
    double ours_ms = 0, theirs_ms = 0;
    DetectOptions as_opencv = lo.detect;  // cv::CascadeClassifier groups as kOpenCv.
    as_opencv.grouping = Grouping::kOpenCv;
    for (const cv::Mat& image : depth_images) {
      auto t = Clock::now();
      auto mine = Detect(models[c].depth, image, as_opencv);
      ours_ms += Since(t) * 1e3;
      t = Clock::now();
      std::vector<cv::Rect> found;
      theirs.detectMultiScale(image, found, lo.detect.scale_factor, lo.detect.min_neighbors, 0);
      theirs_ms += Since(t) * 1e3;
      std::vector<cv::Rect> a;
      for (const Detection& d : *mine) a.push_back(d.box);
      const auto key = [](const cv::Rect& r) { return std::tie(r.y, r.x, r.width, r.height); };
      std::sort(a.begin(), a.end(), [&](auto& x, auto& y) { return key(x) < key(y); });
      std::sort(found.begin(), found.end(), [&](auto& x, auto& y) { return key(x) < key(y); });
      same += a == found;
      ours_total += a.size();
      theirs_total += found.size();
    }
    const double n_images = std::max<size_t>(1, depth_images.size());
    versus.push_back({{"cascade", models[c].depth.name},
                      {"images", depth_images.size()},
                      {"identical_images", same},
                      {"ours_ms_per_image", ours_ms / n_images},
                      {"opencv_ms_per_image", theirs_ms / n_images},
                      {"ours_detections", ours_total},
                      {"opencv_detections", theirs_total}});
    std::fprintf(stderr,
                 "%s: ours %.2f ms/image, cv::CascadeClassifier %.2f ms/image, identical on %zu of "
                 "%zu images\n",
                 models[c].depth.name.c_str(), ours_ms / n_images, theirs_ms / n_images, same,
                 depth_images.size());
  }
  out["detector_vs_opencv"] = versus;
  // Within 2 cm and 2 deg (the person modulo its half turn: the simulated
  // body is symmetric front to back), per detection on stderr.
  const auto within_limits = [](const nlohmann::json& p) {
    return p["translation_error"].get<double>() <= 0.02 &&
           p["rotation_error_symmetric_deg"].get<double>() <= 2;
  };
  int matched = 0, within = 0;
  for (auto& p : poses)
    if (p["matched"]) {
      ++matched;
      p["within"] = within_limits(p);
      within += p["within"].get<bool>();
      std::fprintf(stderr,
                   "  scan %d %-9s t %6.1f cm r %6.1f deg D %5.1f cm free %.2f points %d%s\n",
                   p["scan"].get<int>(), p["class"].get<std::string>().c_str(),
                   p["translation_error"].get<double>() * 100,
                   p["rotation_error_symmetric_deg"].get<double>(), p["d"].get<double>() * 100,
                   p["free_space"].get<double>(), p["points"].get<int>(),
                   p["within"].get<bool>() ? "" : "  <-");
    }
  int oracle_within = 0;
  for (auto& p : oracle) {
    p["within"] = within_limits(p);
    oracle_within += p["within"].get<bool>();
  }
  out["poses"] = poses;
  out["truth_box_poses"] = oracle;
  out["detections"] = detections;
  out["poses_matched"] = matched;
  out["poses_within"] = within;
  out["truth_box_poses_within"] = oracle_within;
  std::fprintf(stderr,
               "poses: %d localized detections matched to objects, %d within 2 cm and 2 deg; from "
               "the truth boxes %d of %zu\n",
               matched, within, oracle_within, oracle.size());
  std::fprintf(stderr,
               "time per scan: median %.1f ms (render %.1f, detect %.1f, ray cast %.1f, match "
               "%.1f, evaluate %.1f)\n",
               out["timing_ms"]["median_total"].get<double>(), sum.render_ms / n, sum.detect_ms / n,
               sum.raycast_ms / n, sum.match_ms / n, sum.evaluate_ms / n);
  std::cout << out.dump(1) << "\n";
  return 0;
}

}  // namespace
}  // namespace percept::localize

int main(int argc, char** argv) { return percept::localize::Run(argc, argv); }
