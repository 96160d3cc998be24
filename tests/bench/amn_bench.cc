// Benchmarks of the amn kind on the real Oakland scans
// ($PERCEPT_SHARED_DATA/oakland, 5-class map data/label_maps/oakland5.txt);
// every benchmark skips with an error when the data is absent. Wall clock
// (everything uses every core); process_cpu_ms is the CPU time of all threads.
//
//  BM_AmnLearn/<reduction>     Train on all seven part-3 files (~620 k labeled
//                              points): features, forests, reduction, max-margin
//                              learning. Counters: reduction_ratio, network
//                              nodes, oracle rounds.
//  BM_AmnLabel                 Label one 100 k-point scan (ao): features +
//                              inference, with a model trained on aj..an.
//  BM_AmnInference/<points>    Inference alone (graph, node classifier, cuts)
//                              on precomputed features, 10 k to 1 M points
//                              (copies of the scans side by side for 1 M).
//  BM_PeerFacadeVsRest         The two-class subproblem facade vs rest on the
//                              same networks (aj..an reduced as the amn does,
//                              ao and ap at full resolution to score; node
//                              features: bias + standardized point features,
//                              edges: bias + relative proximity), learned by
//                              core/learn's max-margin learner and by dlib's
//                              structural_graph_labeling_trainer side by side:
//                              accuracy and facade F1 of each and the
//                              training-time ratio. The models differ a bit:
//                              dlib has one Potts weight vector for both
//                              labels, core/learn one per label.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>
#include <dlib/svm_threaded.h>

#include "core/amn/amn.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/learn/max_margin.h"

namespace percept {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::vector<std::string> kTrain = {"aj", "ak", "al", "am", "an"};
const std::vector<std::string> kAll = {"aj", "ak", "al", "am", "an", "ao", "ap"};

std::string LabelMapPath() {
  const char* root = std::getenv("PERCEPT_SOURCE_ROOT");
  return (fs::path(root ? root : PERCEPT_SOURCE_DIR) / "data/label_maps/oakland5.txt").string();
}

// The labeled scan oakland_part3_<part>, or nothing without the data.
std::optional<cloud::LabeledCloud> Scan(const std::string& part) {
  static std::map<std::string, cloud::LabeledCloud> cache;
  if (auto it = cache.find(part); it != cache.end()) return it->second;
  const char* shared = std::getenv("PERCEPT_SHARED_DATA");
  if (!shared) return std::nullopt;
  const fs::path path =
      fs::path(shared) / "oakland" / ("oakland_part3_" + part + ".xyz_label_conf");
  auto map = cloud::LabelMap::Load(LabelMapPath());
  auto cloud = cloud::ReadOakland(path.string());
  if (!map.ok() || !cloud.ok()) return std::nullopt;
  auto labeled = cloud::ApplyLabelMap(*std::move(cloud), *map, part);
  if (!labeled.ok()) return std::nullopt;
  return cache[part] = *std::move(labeled);
}

std::optional<std::vector<cloud::LabeledCloud>> Scans(const std::vector<std::string>& parts) {
  std::vector<cloud::LabeledCloud> scans;
  for (const auto& part : parts) {
    auto scan = Scan(part);
    if (!scan) return std::nullopt;
    scans.push_back(*std::move(scan));
  }
  return scans;
}

std::vector<std::string> ClassNames() {
  auto map = cloud::LabelMap::Load(LabelMapPath());
  return map.ok() ? map->class_names() : std::vector<std::string>{};
}

double ProcessCpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

void SetCpu(benchmark::State& state, double cpu_start) {
  state.counters["process_cpu_ms"] =
      1e3 * (ProcessCpuSeconds() - cpu_start) / static_cast<double>(state.iterations());
}

constexpr const char* kNoData = "needs $PERCEPT_SHARED_DATA/oakland";

// The model of the labeling benchmarks: defaults, trained on aj..an.
const amn::Model* LabelingModel() {
  static const std::unique_ptr<amn::Model> model = []() -> std::unique_ptr<amn::Model> {
    auto scans = Scans(kTrain);
    if (!scans) return nullptr;
    auto trained = amn::Train(*scans, ClassNames(), amn::Options());
    return trained.ok() ? std::make_unique<amn::Model>(*std::move(trained)) : nullptr;
  }();
  return model.get();
}

void BM_AmnLearn(benchmark::State& state) {
  auto scans = Scans(kAll);
  if (!scans) return state.SkipWithError(kNoData);
  amn::Options options;
  options.reduction = static_cast<amn::ReductionMode>(state.range(0));
  const double cpu = ProcessCpuSeconds();
  amn::TrainingStats stats;
  for (auto _ : state) {
    auto model = amn::Train(*scans, ClassNames(), options);
    if (!model.ok()) return state.SkipWithError(std::string(model.status().message()).c_str());
    stats = model->training();
  }
  SetCpu(state, cpu);
  state.counters["input_points"] = static_cast<double>(stats.input_points);
  state.counters["network_nodes"] = static_cast<double>(stats.network_nodes);
  state.counters["reduction_ratio"] = stats.reduction_ratio;
  state.counters["oracle_rounds"] = stats.oracle_rounds;
}
BENCHMARK(BM_AmnLearn)
    ->ArgName("reduction")
    ->Arg(static_cast<int>(amn::ReductionMode::kPureSubtrees))
    ->Arg(static_cast<int>(amn::ReductionMode::kFixedDepth))
    ->Arg(static_cast<int>(amn::ReductionMode::kNone))
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

void BM_AmnLabel(benchmark::State& state) {
  const amn::Model* model = LabelingModel();
  auto scan = Scan("ao");
  if (!model || !scan) return state.SkipWithError(kNoData);
  const double cpu = ProcessCpuSeconds();
  for (auto _ : state) {
    auto labeling = amn::Label(*model, scan->cloud);
    if (!labeling.ok()) return state.SkipWithError("label failed");
    benchmark::DoNotOptimize(labeling->labels.data());
  }
  SetCpu(state, cpu);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * scan->cloud.size()));
  state.counters["points"] = static_cast<double>(scan->cloud.size());
}
BENCHMARK(BM_AmnLabel)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

// `count` points: a prefix of ao, or copies of all scans 2 km apart.
struct Synthetic {
  cloud::Points points;
  Eigen::MatrixXf features;
};

const Synthetic* Cloud(size_t count, const amn::Model& model) {
  static std::map<size_t, Synthetic> cache;
  if (auto it = cache.find(count); it != cache.end()) return &it->second;
  Synthetic s;
  for (size_t copy = 0; s.points.size() < count; ++copy) {
    for (const auto& part : kAll) {
      auto scan = Scan(count <= 100000 ? "ao" : part);
      if (!scan) return nullptr;
      auto points = cloud::ReadPoints(scan->cloud);
      if (!points.ok()) return nullptr;
      for (const auto& p : *points) {
        if (s.points.size() == count) break;
        if (p.allFinite()) s.points.push_back(p + Eigen::Vector3f(2000.0f * copy, 0, 0));
      }
      if (count <= 100000 || s.points.size() == count) break;
    }
  }
  auto features = features::ComputeFeatures(s.points, model.feature_options());
  if (!features.ok()) return nullptr;
  s.features = *std::move(features);
  return &(cache[count] = std::move(s));
}

void BM_AmnInference(benchmark::State& state) {
  const amn::Model* model = LabelingModel();
  if (!model) return state.SkipWithError(kNoData);
  const Synthetic* input = Cloud(static_cast<size_t>(state.range(0)), *model);
  if (!input) return state.SkipWithError(kNoData);
  const double cpu = ProcessCpuSeconds();
  for (auto _ : state) {
    auto labeling = amn::LabelFeatures(*model, input->points, input->features);
    if (!labeling.ok()) return state.SkipWithError("inference failed");
    benchmark::DoNotOptimize(labeling->labels.data());
  }
  SetCpu(state, cpu);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * input->points.size()));
  state.counters["points"] = static_cast<double>(input->points.size());
}
BENCHMARK(BM_AmnInference)
    ->ArgName("points")
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// ---- The peer: facade vs rest, core/learn against dlib. ----

using DlibVector = dlib::matrix<double, 0, 1>;
using DlibGraph = dlib::graph<DlibVector, DlibVector>::kernel_1a_c;

// Node features [1, standardized point features]; edge features [1,
// exp(-d / spacing)], the same for both learners.
struct Network {
  learn::AssociativeExample example;  // Labels 1 = facade.
};

constexpr int kFacade = 2;

std::optional<Network> BuildNetwork(const cloud::LabeledCloud& scan, bool reduce,
                                    const Eigen::VectorXf& mean, const Eigen::VectorXf& scale,
                                    const features::FeatureOptions& feature_options) {
  auto all = cloud::ReadPoints(scan.cloud);
  if (!all.ok()) return std::nullopt;
  cloud::Points points;
  std::vector<int32_t> labels;
  std::vector<Eigen::Index> rows;
  cloud::Points finite;
  for (uint32_t i : cloud::FiniteIndices(*all)) finite.push_back((*all)[i]);
  auto features = features::ComputeFeatures(finite, feature_options);
  if (!features.ok()) return std::nullopt;
  const auto finite_index = cloud::FiniteIndices(*all);
  for (size_t r = 0; r < finite_index.size(); ++r) {
    const int32_t y = scan.labels[finite_index[r]];
    if (y < 0) continue;
    points.push_back(finite[r]);
    labels.push_back(y == kFacade ? 1 : 0);
    rows.push_back(static_cast<Eigen::Index>(r));
  }
  const Eigen::MatrixXf labeled = (*features)(rows, Eigen::all);
  const amn::Options defaults;
  auto reduction =
      amn::ReduceKdTree(points, labels, reduce ? defaults.reduction : amn::ReductionMode::kNone,
                        defaults.d_max, static_cast<size_t>(defaults.max_merge));
  if (!reduction.ok()) return std::nullopt;
  const Eigen::MatrixXf raw = amn::GroupMeans(labeled, *reduction);
  auto graph = amn::BuildGraph(reduction->points, amn::GraphOptions());
  if (!graph.ok()) return std::nullopt;
  Network network;
  learn::AssociativeExample& e = network.example;
  e.node_features.resize(raw.rows(), raw.cols() + 1);
  e.node_features.col(0).setOnes();
  e.node_features.rightCols(raw.cols()) =
      ((raw.rowwise() - mean.transpose()).array().rowwise() * scale.transpose().array()).matrix();
  e.edge_features.resize(static_cast<Eigen::Index>(graph->edges.size()), 2);
  for (size_t k = 0; k < graph->edges.size(); ++k) {
    const auto [i, j] = graph->edges[k];
    const float spacing = 0.5f * (graph->spacing[i] + graph->spacing[j]);
    e.edge_features(static_cast<Eigen::Index>(k), 0) = 1.0f;
    e.edge_features(static_cast<Eigen::Index>(k), 1) =
        spacing > 0 ? std::exp(-graph->length[k] / spacing) : 1.0f;
  }
  e.edges = std::move(graph->edges);
  e.labels = std::move(reduction->labels);
  return network;
}

void ToDlib(const learn::AssociativeExample& e, DlibGraph* graph) {
  DlibGraph& g = *graph;
  g.clear();
  g.set_number_of_nodes(e.labels.size());
  for (size_t i = 0; i < e.labels.size(); ++i) {
    g.node(i).data.set_size(e.node_features.cols());
    for (Eigen::Index d = 0; d < e.node_features.cols(); ++d) {
      g.node(i).data(d) = e.node_features(static_cast<Eigen::Index>(i), d);
    }
  }
  for (size_t k = 0; k < e.edges.size(); ++k) {
    const auto [i, j] = e.edges[k];
    g.add_edge(i, j);
    DlibVector& x = dlib::edge(g, i, j);
    x.set_size(e.edge_features.cols());
    for (Eigen::Index d = 0; d < e.edge_features.cols(); ++d) {
      x(d) = e.edge_features(static_cast<Eigen::Index>(k), d);
    }
  }
}

double Accuracy(const std::vector<int32_t>& truth, const std::vector<int32_t>& predicted) {
  size_t correct = 0;
  for (size_t i = 0; i < truth.size(); ++i) correct += truth[i] == predicted[i];
  return truth.empty() ? 0 : static_cast<double>(correct) / static_cast<double>(truth.size());
}

// F1 of label 1 (facade).
double F1(const std::vector<int32_t>& truth, const std::vector<int32_t>& predicted) {
  double tp = 0, fp = 0, fn = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    tp += truth[i] == 1 && predicted[i] == 1;
    fp += truth[i] == 0 && predicted[i] == 1;
    fn += truth[i] == 1 && predicted[i] == 0;
  }
  return tp > 0 ? 2 * tp / (2 * tp + fp + fn) : 0;
}

void BM_PeerFacadeVsRest(benchmark::State& state) {
  auto train_scans = Scans(kTrain);
  auto test_scans = Scans({"ao", "ap"});
  if (!train_scans || !test_scans) return state.SkipWithError(kNoData);
  const features::FeatureOptions feature_options;
  // Standardization from the first training scan's features.
  auto first = cloud::ReadPoints((*train_scans)[0].cloud);
  if (!first.ok()) return state.SkipWithError("bad scan");
  cloud::Points finite;
  for (uint32_t i : cloud::FiniteIndices(*first)) finite.push_back((*first)[i]);
  auto f = features::ComputeFeatures(finite, feature_options);
  if (!f.ok()) return state.SkipWithError("features failed");
  const Eigen::VectorXf mean = f->colwise().mean().transpose();
  const Eigen::VectorXf scale =
      (((f->rowwise() - mean.transpose()).array().square().colwise().mean()).sqrt() + 1e-6f)
          .inverse()
          .transpose();

  std::vector<learn::AssociativeExample> train, test;
  for (const auto& scan : *train_scans) {
    auto n = BuildNetwork(scan, true, mean, scale, feature_options);
    if (!n) return state.SkipWithError("network failed");
    train.push_back(std::move(n->example));
  }
  for (const auto& scan : *test_scans) {
    auto n = BuildNetwork(scan, false, mean, scale, feature_options);
    if (!n) return state.SkipWithError("network failed");
    test.push_back(std::move(n->example));
  }
  size_t train_nodes = 0;
  dlib::array<DlibGraph> dlib_train;
  std::vector<std::vector<bool>> dlib_labels;
  dlib_train.resize(train.size());
  for (size_t s = 0; s < train.size(); ++s) {
    train_nodes += train[s].labels.size();
    ToDlib(train[s], &dlib_train[s]);
    dlib_labels.emplace_back(train[s].labels.begin(), train[s].labels.end());
  }
  // The same problem for both: C per node mean (ours) = C per network
  // sum (dlib) * mean network size.
  const double c = 1.0;
  learn::MaxMarginOptions ours;
  ours.c = c;
  ours.epsilon = 1e-3;
  dlib::structural_graph_labeling_trainer<DlibVector> peer;
  peer.set_c(c * static_cast<double>(train.size()) / static_cast<double>(train_nodes));
  peer.set_epsilon(1e-3 * static_cast<double>(train_nodes) / static_cast<double>(train.size()));
  peer.set_num_threads(std::max(1u, std::thread::hardware_concurrency()));

  double ours_seconds = 0, dlib_seconds = 0, ours_accuracy = 0, dlib_accuracy = 0, ours_f1 = 0,
         dlib_f1 = 0;
  for (auto _ : state) {
    auto start = Clock::now();
    auto learned = learn::LearnMaxMargin(train, 2, ours);
    ours_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    if (!learned.ok()) return state.SkipWithError("max-margin failed");
    start = Clock::now();
    const dlib::graph_labeler<DlibVector> labeler = peer.train(dlib_train, dlib_labels);
    dlib_seconds = std::chrono::duration<double>(Clock::now() - start).count();

    std::vector<int32_t> truth, ours_labels, dlib_labels_out;
    for (const auto& e : test) {
      auto map = learn::MinimizeAssociative(
          learned->weights.Energy(e.node_features, e.edges, e.edge_features));
      if (!map.ok()) return state.SkipWithError("inference failed");
      DlibGraph graph;
      ToDlib(e, &graph);
      const std::vector<bool> peer_labels = labeler(graph);
      truth.insert(truth.end(), e.labels.begin(), e.labels.end());
      ours_labels.insert(ours_labels.end(), map->labels.begin(), map->labels.end());
      dlib_labels_out.insert(dlib_labels_out.end(), peer_labels.begin(), peer_labels.end());
    }
    ours_accuracy = Accuracy(truth, ours_labels);
    dlib_accuracy = Accuracy(truth, dlib_labels_out);
    ours_f1 = F1(truth, ours_labels);
    dlib_f1 = F1(truth, dlib_labels_out);
  }
  state.counters["train_nodes"] = static_cast<double>(train_nodes);
  state.counters["percept_seconds"] = ours_seconds;
  state.counters["dlib_seconds"] = dlib_seconds;
  state.counters["time_ratio_dlib_over_percept"] = dlib_seconds / std::max(ours_seconds, 1e-9);
  state.counters["percept_accuracy"] = ours_accuracy;
  state.counters["dlib_accuracy"] = dlib_accuracy;
  state.counters["percept_facade_f1"] = ours_f1;
  state.counters["dlib_facade_f1"] = dlib_f1;
}
BENCHMARK(BM_PeerFacadeVsRest)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace percept

BENCHMARK_MAIN();
