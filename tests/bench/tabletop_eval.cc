// percept_tabletop_eval: the bln paper's Table I / II on simulated
// composite-sensor table settings (core/sim: TOF with amplitude and
// confidence, registered colour and thermal cameras), and the mOSD
// segmentation and boxes-vs-cylinders figures on real Kinect data. Prints
// one JSON object (for docs/benchmarks/tabletop.sh) and the tables on stderr.
//
//   percept_tabletop_eval [--train N] [--test M] [--test-objects K] [--validation]
//                         [--test-seed S]
//                         [--dump FILE]   (every candidate's features, JSON)
//                         [--laplace X] [--max-clusters N] [--low-confidence X]
//                         [--amplitude-components 0|1] [--ray-height 0|1]
//                         [--smooth-deg X] [--max-relations N]
//                         [--declarations FILE]  (a model file instead of
//                                                 data/bln/tabletop.bln)
//                                          (options to compare, on --validation)
//   percept_tabletop_eval --image SEED FILE   (a view's candidates and ellipses)
//   percept_tabletop_eval --mosd-only [--declarations FILE]   (the mOSD figures)
//
// Training scenes use seeds 1..N (8 objects each; 80 by default, about 600
// candidates as the paper's 570 training objects), test scenes seeds
// 100001.. (30 by default, K = 12 objects, more touching: the paper's
// cluttered test scene).
// --validation uses seeds 200001.. instead: options are chosen there, never
// on the test seeds. --test-seed S: seeds S.. (a second validation range,
// e.g. 300001, to check a choice made on the first).
// Rows: the full model, no relations between components, no 2D data, no
// 3D data (2D and thermal only), and a decision tree (cv::ml::DTrees) on
// the same features.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <set>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ml.hpp>

#include "core/cloud/io.h"
#include "core/tabletop/categorizer.h"
#include "core/tabletop/scoring.h"
#include "tests/core/tabletop/mosd_eval.h"
#include "tests/core/tabletop/sim_views.h"

namespace percept::tabletop {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

const std::vector<std::string> kClasses = {"box",    "plate",      "glass",    "mug",
                                           "bottle", "silverware", "ambiguous"};
constexpr int kAmbiguous = 6;

struct Extracted {
  std::vector<std::vector<LabeledObject>> views;
  double seconds = 0;
  int scenes = 0;
};

absl::StatusOr<Extracted> Extract(uint64_t first_seed, int count, int objects, double touching,
                                  const CategorizerOptions& options) {
  Extracted e;
  for (int k = 0; k < count; ++k) {
    auto v = testing::SimulateView(
        first_seed + k,
        {{"objects", std::to_string(objects)}, {"touching_probability", std::to_string(touching)}});
    if (!v.ok()) return v.status();
    const auto start = Clock::now();
    auto objs = ExtractLabeledObjects(v->View(), kAmbiguous, options);
    if (!objs.ok()) return objs.status();
    e.seconds += Since(start);
    e.views.push_back(*std::move(objs));
    ++e.scenes;
  }
  return e;
}

eval::ConfusionMatrix Score(const Categorizer& c, const Extracted& test) {
  eval::ConfusionMatrix m(kClasses);
  for (const auto& view : test.views) {
    std::vector<ObjectFeatures> features;
    for (const auto& o : view) features.push_back(o.features);
    auto result = c.Infer(features);
    if (!result.ok()) continue;
    for (size_t k = 0; k < view.size(); ++k) m.Add(view[k].category, (*result)[k].category);
  }
  return m;
}

// The decision tree's feature vector: every attribute (0 when absent), the
// ellipse parameters' means, the relation counts and the appearance (1 for
// a low-confidence region).
std::vector<float> TreeFeatures(const ObjectFeatures& f, const std::vector<std::string>& names) {
  std::vector<float> x;
  for (const auto& n : names) {
    const auto it = f.attributes.find(n);
    x.push_back(it == f.attributes.end() ? 0.f : static_cast<float>(it->second));
  }
  double ratio = 0, tilt = 0;
  for (const auto& e : f.ellipses) ratio += e.ratio, tilt += e.tilt_deg;
  const double n = std::max<size_t>(1, f.ellipses.size());
  x.push_back(static_cast<float>(ratio / n));
  x.push_back(static_cast<float>(tilt / n));
  int above = 0, front = 0;
  for (const auto& r : f.relations) above += r.level != "same", front += r.depth != "same";
  x.push_back(static_cast<float>(above));
  x.push_back(static_cast<float>(front));
  const auto appearance = f.labels.find("appearance");
  x.push_back(appearance != f.labels.end() && appearance->second == "low_confidence" ? 1.f : 0.f);
  return x;
}

eval::ConfusionMatrix DecisionTree(const Extracted& train, const Extracted& test) {
  std::set<std::string> all;
  for (const auto& v : train.views)
    for (const auto& o : v)
      for (const auto& [k, value] : o.features.attributes) all.insert(k);
  const std::vector<std::string> names(all.begin(), all.end());
  cv::Mat samples, responses;
  for (const auto& v : train.views) {
    for (const auto& o : v) {
      samples.push_back(cv::Mat(TreeFeatures(o.features, names)).t());
      responses.push_back(o.category);
    }
  }
  auto tree = cv::ml::DTrees::create();
  tree->setMaxDepth(12);
  tree->setMinSampleCount(2);
  tree->setCVFolds(0);
  tree->train(samples, cv::ml::ROW_SAMPLE, responses);
  eval::ConfusionMatrix m(kClasses);
  for (const auto& v : test.views) {
    for (const auto& o : v) {
      const cv::Mat x = cv::Mat(TreeFeatures(o.features, names)).t();
      m.Add(o.category, static_cast<int32_t>(tree->predict(x)));
    }
  }
  return m;
}

// How each ground-truth object of the test scenes was segmented, per
// category: found (a candidate with IoU >= 0.5), merged (one candidate holds
// most of its points together with other objects), partial (its largest
// share in a candidate is under half) or missed (in no candidate).
nlohmann::json SegmentationByCategory(uint64_t first_seed, int count, int objects, double touching,
                                      const CategorizerOptions& options) {
  struct Outcome {
    int objects = 0, found = 0, merged = 0, partial = 0, missed = 0;
    int64_t points = 0;
  };
  std::vector<Outcome> outcome(testing::SimCategories().size());
  for (int k = 0; k < count; ++k) {
    auto v = testing::SimulateView(
        first_seed + k,
        {{"objects", std::to_string(objects)}, {"touching_probability", std::to_string(touching)}});
    if (!v.ok()) continue;
    auto seg = Segment(v->cloud, options.segmentation);
    if (!seg.ok()) continue;
    std::map<int32_t, int> category;
    std::map<int32_t, int64_t> size;
    for (size_t i = 0; i < v->instance.size(); ++i) {
      if (v->instance[i] < 0) continue;
      category[v->instance[i]] = v->category[i];
      ++size[v->instance[i]];
    }
    std::vector<int32_t> owner(v->instance.size(), -1);
    for (size_t c = 0; c < seg->objects.size(); ++c)
      for (uint32_t i : seg->objects[c].indices) owner[i] = static_cast<int32_t>(c);
    for (const auto& [id, n] : size) {
      Outcome& o = outcome[category[id]];
      ++o.objects;
      o.points += n;
      std::map<int32_t, int64_t> shares;
      for (size_t i = 0; i < owner.size(); ++i)
        if (v->instance[i] == id && owner[i] >= 0) ++shares[owner[i]];
      if (shares.empty()) {
        ++o.missed;
        continue;
      }
      auto best = std::max_element(shares.begin(), shares.end(),
                                   [](auto& a, auto& b) { return a.second < b.second; });
      double candidate = 0;  // Scored points of the candidate (as MatchInstance counts).
      for (uint32_t i : seg->objects[best->first].indices) candidate += v->instance[i] != kUnscored;
      const double iou = best->second / (candidate + n - best->second);
      if (iou >= 0.5)
        ++o.found;
      else if (2 * best->second >= n)
        ++o.merged;
      else
        ++o.partial;
    }
  }
  nlohmann::json j = nlohmann::json::object();
  for (size_t c = 0; c < outcome.size(); ++c) {
    const Outcome& o = outcome[c];
    j[testing::SimCategories()[c]] = {
        {"objects", o.objects}, {"found", o.found},
        {"merged", o.merged},   {"partial", o.partial},
        {"missed", o.missed},   {"mean_points", o.objects ? o.points / o.objects : 0}};
    std::fprintf(stderr,
                 "%-10s objects %3d found %3d merged %3d partial %3d missed %3d points %lld\n",
                 testing::SimCategories()[c].c_str(), o.objects, o.found, o.merged, o.partial,
                 o.missed, static_cast<long long>(o.objects ? o.points / o.objects : 0));
  }
  return j;
}

// Every candidate's features and truth (for looking at the data: --dump).
// Each learned feature's EM bins: means, sigmas, weights (--dump).
nlohmann::json DumpDiscretizers(const Categorizer& c) {
  v1::BlnParams params;
  c.ToProto(&params);
  nlohmann::json out = nlohmann::json::object();
  for (const auto& d : params.discretizers()) {
    out[d.feature()] = {{"mean", std::vector<double>(d.mean().begin(), d.mean().end())},
                        {"sigma", std::vector<double>(d.sigma().begin(), d.sigma().end())},
                        {"weight", std::vector<double>(d.weight().begin(), d.weight().end())}};
  }
  return out;
}

nlohmann::json DumpObjects(const Extracted& e, const Categorizer* c) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t v = 0; v < e.views.size(); ++v) {
    std::vector<CategorizedObject> predicted;
    if (c != nullptr) {
      std::vector<ObjectFeatures> features;
      for (const auto& o : e.views[v]) features.push_back(o.features);
      if (auto r = c->Infer(features); r.ok()) predicted = *std::move(r);
    }
    for (size_t k = 0; k < e.views[v].size(); ++k) {
      const LabeledObject& o = e.views[v][k];
      nlohmann::json j = {{"view", v},
                          {"category", kClasses[o.category]},
                          {"attributes", o.features.attributes},
                          {"labels", o.features.labels}};
      if (k < predicted.size()) {
        j["predicted"] = kClasses[predicted[k].category];
        j["posterior"] = predicted[k].posterior;
      }
      for (const auto& c : o.features.components)
        j["components"].push_back({{"role", RoleName(c.role)},
                                   {"points", c.points},
                                   {"height", c.height},
                                   {"range", c.range}});
      for (const auto& r : o.features.relations)
        j["relations"].push_back({r.first, r.second, r.level, r.depth});
      for (const auto& x : o.features.ellipses)
        j["ellipses"].push_back({{"ratio", x.ratio}, {"tilt", x.tilt_deg}, {"a", x.a}});
      out.push_back(j);
    }
  }
  return out;
}

nlohmann::json Row(const std::string& name, const eval::ConfusionMatrix& m) {
  std::fprintf(stderr, "%s\n%s\n", name.c_str(), PaperTable(m, "ambiguous").c_str());
  nlohmann::json j = PaperJson(m, "ambiguous");
  j["name"] = name;
  return j;
}

nlohmann::json MosdJson(const std::string& declarations) {
  nlohmann::json j;
  auto seg = testing::MosdSegmentation();
  if (seg.ok()) {
    const auto score = [](const SegmentationScore& s) {
      return nlohmann::json{{"candidates", s.candidates},
                            {"objects", s.objects},
                            {"matched", s.matched},
                            {"precision", s.precision()},
                            {"recall", s.recall()}};
    };
    j["segmentation"] = {{"objects", score(seg->objects)},
                         {"parts", score(seg->parts)},
                         {"seconds_per_scene", seg->seconds_per_scene}};
  }
  auto cat = testing::MosdBoxesVsCylinders(declarations);
  if (cat.ok()) {
    j["boxes_vs_cylinders"] = {{"correct", cat->correct},
                               {"scored", cat->scored},
                               {"accuracy", cat->accuracy()},
                               {"train_seconds", cat->train_seconds},
                               {"seconds_per_scene", cat->test_seconds_per_scene}};
  }
  return j;
}

// The colour image of one view with every candidate's projected outline
// (blue) and the ellipses kept on it (green): --image SEED FILE.
int DrawView(uint64_t seed, const std::string& file) {
  auto v = testing::SimulateView(seed, {{"objects", "12"}, {"touching_probability", "0.4"}});
  if (!v.ok() || !v->images.color) return std::fprintf(stderr, "no view\n"), 1;
  const CategorizerOptions options = testing::SimOptions();
  auto seg = Segment(v->cloud, options.segmentation);
  if (!seg.ok()) return std::fprintf(stderr, "%s\n", seg.status().ToString().c_str()), 1;
  auto features = ComputeFeatures(v->cloud, *seg, v->images, options.features);
  if (!features.ok()) return 1;
  const CameraImage& cam = *v->images.color;
  cv::Mat out = cam.image.clone();
  auto points = cloud::ReadPoints(v->cloud);
  const Eigen::Isometry3d to_camera = cam.camera_in_cloud.inverse();
  for (size_t k = 0; k < seg->objects.size(); ++k) {
    for (uint32_t i : seg->objects[k].indices) {
      const Eigen::Vector3d c = to_camera * (*points)[i].cast<double>();
      if (c.z() <= 0) continue;
      cv::circle(out, {int(cam.fx * c.x() / c.z() + cam.cx), int(cam.fy * c.y() / c.z() + cam.cy)},
                 1, {255, 0, 0}, -1);
    }
    for (const auto& e : (*features)[k].ellipses)
      cv::ellipse(out,
                  cv::RotatedRect({float(e.center_u), float(e.center_v)},
                                  {float(2 * e.a), float(2 * e.b)}, float(e.angle_deg)),
                  {0, 255, 0}, 1);
  }
  cv::imwrite(file, out);
  return 0;
}

// The default model file, or the given one's text; false after saying why.
bool ReadDeclarations(const std::string& file, std::string* declarations) {
  *declarations = DefaultDeclarations();
  if (file.empty()) return true;
  std::ifstream in(file);
  if (!in) return std::fprintf(stderr, "cannot read %s\n", file.c_str()), false;
  declarations->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

// --mosd-only: the mOSD figures alone (JSON), e.g. to check a model file.
int MosdOnly(const std::string& declarations_file) {
  std::string declarations;
  if (!ReadDeclarations(declarations_file, &declarations)) return 1;
  if (testing::MosdDir().empty()) return std::fprintf(stderr, "no mOSD data\n"), 1;
  std::cout << MosdJson(declarations).dump(2) << std::endl;
  return 0;
}

int Run(int train_scenes, int test_scenes, int test_objects, uint64_t test_seed,
        const std::string& dump, double laplace, int max_clusters, double low_confidence,
        int amplitude_components, int ray_height, double smooth_deg, int max_relations,
        const std::string& declarations_file) {
  std::string declarations;
  if (!ReadDeclarations(declarations_file, &declarations)) return 1;
  CategorizerOptions options = testing::SimOptions();
  if (smooth_deg >= 0) options.segmentation.component_smooth_deg = smooth_deg;
  if (max_relations >= 0) options.features.max_relations = max_relations;
  if (amplitude_components >= 0)
    options.segmentation.amplitude_components = amplitude_components != 0;
  if (ray_height >= 0) options.segmentation.low_confidence_ray_height = ray_height != 0;
  if (low_confidence >= 0) options.segmentation.low_confidence_share = low_confidence;
  if (laplace >= 0) options.laplace = laplace;
  if (max_clusters > 0) options.discretizer.max_clusters = max_clusters;
  auto train = Extract(1, train_scenes, 8, 0.2, options);
  if (!train.ok()) return std::fprintf(stderr, "%s\n", train.status().ToString().c_str()), 1;
  auto test = Extract(test_seed, test_scenes, test_objects, 0.4, options);
  if (!test.ok()) return std::fprintf(stderr, "%s\n", test.status().ToString().c_str()), 1;
  nlohmann::json rows = nlohmann::json::array();
  double full_train_s = 0;
  const std::vector<std::pair<std::string, std::vector<std::string>>> variants = {
      {"full model", {}},
      {"no relations between components", {"relations"}},
      {"no 2D data", {"2d"}},
      {"no 3D data", {"3d", "relations"}}};
  for (const auto& [name, without] : variants) {
    CategorizerOptions o = options;
    o.without = without;
    const auto start = Clock::now();
    auto c = Categorizer::TrainOnObjects(train->views, kClasses, declarations, o);
    if (!c.ok()) return std::fprintf(stderr, "%s\n", c.status().ToString().c_str()), 1;
    if (without.empty()) full_train_s = Since(start);
    if (without.empty() && !dump.empty()) {
      std::ofstream(dump) << nlohmann::json{
          {"train", DumpObjects(*train, &*c)},
          {"test", DumpObjects(*test, &*c)},
          {"discretizers",
           DumpDiscretizers(*c)}}.dump();
    }
    rows.push_back(Row(name, Score(*c, *test)));
  }
  rows.push_back(Row("decision tree", DecisionTree(*train, *test)));
  size_t train_objects = 0, test_objects_n = 0;
  for (const auto& v : train->views) train_objects += v.size();
  for (const auto& v : test->views) test_objects_n += v.size();
  nlohmann::json out = {{"train_scenes", train_scenes},
                        {"test_first_seed", test_seed},
                        {"test_scenes", test_scenes},
                        {"train_objects", train_objects},
                        {"test_objects", test_objects_n},
                        {"rows", rows},
                        {"seconds",
                         {{"train_features", train->seconds},
                          {"train_bln", full_train_s},
                          {"train_total", train->seconds + full_train_s},
                          {"test_features_per_scene", test->seconds / std::max(1, test->scenes)}}}};
  out["test_segmentation"] =
      SegmentationByCategory(test_seed, test_scenes, test_objects, 0.4, options);
  if (!testing::MosdDir().empty()) out["mosd"] = MosdJson(declarations);
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace
}  // namespace percept::tabletop

int main(int argc, char** argv) {
  int train = 80, test = 30, objects = 12;
  uint64_t test_seed = 100001;
  std::string dump, declarations;
  double laplace = -1, low_confidence = -1, smooth_deg = -1;
  int max_clusters = 0, amplitude_components = -1, ray_height = -1, max_relations = -1;
  bool mosd_only = false;
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--validation") {
      test_seed = 200001;
      --i;
      continue;
    }
    if (flag == "--mosd-only") {
      mosd_only = true;
      --i;
      continue;
    }
    if (flag == "--test-seed" && i + 1 < argc) {
      test_seed = std::strtoull(argv[i + 1], nullptr, 10);
      continue;
    }
    if (flag == "--image" && i + 2 < argc)
      return percept::tabletop::DrawView(std::atoll(argv[i + 1]), argv[i + 2]);
    if (flag == "--laplace" && i + 1 < argc) {
      laplace = std::atof(argv[i + 1]);
      continue;
    }
    if (flag == "--low-confidence" && i + 1 < argc) {
      low_confidence = std::atof(argv[i + 1]);
      continue;
    }
    if (flag == "--max-relations" && i + 1 < argc) {
      max_relations = std::atoi(argv[i + 1]);
      continue;
    }
    if (flag == "--smooth-deg" && i + 1 < argc) {
      smooth_deg = std::atof(argv[i + 1]);
      continue;
    }
    if (flag == "--ray-height" && i + 1 < argc) {
      ray_height = std::atoi(argv[i + 1]);
      continue;
    }
    if (flag == "--amplitude-components" && i + 1 < argc) {
      amplitude_components = std::atoi(argv[i + 1]);
      continue;
    }
    if (flag == "--max-clusters" && i + 1 < argc) {
      max_clusters = std::atoi(argv[i + 1]);
      continue;
    }
    if (flag == "--declarations" && i + 1 < argc) {
      declarations = argv[i + 1];
      continue;
    }
    if (flag == "--dump" && i + 1 < argc) {
      dump = argv[i + 1];
      continue;
    }
    int* target = flag == "--train"          ? &train
                  : flag == "--test"         ? &test
                  : flag == "--test-objects" ? &objects
                                             : nullptr;
    if (target == nullptr) return std::fprintf(stderr, "unknown flag %s\n", argv[i]), 1;
    if (i + 1 >= argc) return std::fprintf(stderr, "%s needs a value\n", argv[i]), 1;
    *target = std::atoi(argv[i + 1]);
  }
  if (mosd_only) return percept::tabletop::MosdOnly(declarations);
  return percept::tabletop::Run(train, test, objects, test_seed, dump, laplace, max_clusters,
                                low_confidence, amplitude_components, ray_height, smooth_deg,
                                max_relations, declarations);
}
