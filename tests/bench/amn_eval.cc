// percept_amn_eval: trains the amn and the pointwise model on the same
// Oakland files, labels the validation files with both and prints one JSON
// object: per model the eval keys of `percept eval --json`
// (overall_accuracy, macro_f1, per_class, confusion, class_names) plus
// seconds.train, seconds.infer (mean per validation file: features +
// inference) and, for amn, the training reduction ratio; "forest_only"
// scores the AMN's node classifier alone (no edges), as an ablation. For
// docs/BENCHMARKS.md (a script puts the numbers there).
//
//   percept_amn_eval [--data DIR] [--label-map FILE]
//                    [--train aj,ak,al,am,an] [--validate ao,ap]
//                    [--param KEY=VALUE]... [--pointwise-param KEY=VALUE]...
//                    [--no-pointwise] [--cross-validate]
//
// --cross-validate runs three fixed splits of the seven files instead
// (validating on ao+ap, ak+an, aj+am) and adds "pooled": the scores of the
// three validation confusions summed.
//
// DIR defaults to $PERCEPT_SHARED_DATA/oakland; files are named by their
// suffix (oakland_part3_<suffix>.xyz_label_conf) or by a path.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/strings/str_split.h"
#include "core/amn/amn.h"
#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/eval/confusion.h"
#include "core/pointwise/pointwise.h"

namespace {

namespace fs = std::filesystem;
using namespace percept;
using Clock = std::chrono::steady_clock;

struct Args {
  fs::path data;
  std::string label_map = std::string(PERCEPT_SOURCE_DIR) + "/data/label_maps/oakland5.txt";
  std::vector<std::string> train = {"aj", "ak", "al", "am", "an"};
  std::vector<std::string> validate = {"ao", "ap"};
  std::map<std::string, std::string> amn, pointwise;
  bool with_pointwise = true;
  bool cross_validate = false;
};

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

[[noreturn]] void Fail(const std::string& message) {
  std::cerr << "percept_amn_eval: " << message << "\n";
  std::exit(2);
}

void AddParam(const std::string& text, std::map<std::string, std::string>* params) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos) Fail("--param wants KEY=VALUE, got " + text);
  (*params)[text.substr(0, eq)] = text.substr(eq + 1);
}

Args Parse(int argc, char** argv) {
  Args args;
  const char* shared = std::getenv("PERCEPT_SHARED_DATA");
  if (shared) args.data = fs::path(shared) / "oakland";
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Fail(flag + " needs a value");
      return argv[++i];
    };
    if (flag == "--data") {
      args.data = value();
    } else if (flag == "--label-map") {
      args.label_map = value();
    } else if (flag == "--train") {
      args.train = absl::StrSplit(value(), ',', absl::SkipEmpty());
    } else if (flag == "--validate") {
      args.validate = absl::StrSplit(value(), ',', absl::SkipEmpty());
    } else if (flag == "--param") {
      AddParam(value(), &args.amn);
    } else if (flag == "--pointwise-param") {
      AddParam(value(), &args.pointwise);
    } else if (flag == "--no-pointwise") {
      args.with_pointwise = false;
    } else if (flag == "--cross-validate") {
      args.cross_validate = true;
    } else {
      Fail("unknown flag " + flag);
    }
  }
  if (args.data.empty()) Fail("no --data and PERCEPT_SHARED_DATA is unset");
  return args;
}

cloud::LabeledCloud Load(const Args& args, const std::string& name, const cloud::LabelMap& map) {
  fs::path path = name;
  if (!fs::exists(path)) path = args.data / ("oakland_part3_" + name + ".xyz_label_conf");
  auto cloud = cloud::ReadOakland(path.string());
  if (!cloud.ok()) Fail(std::string(cloud.status().message()));
  auto labeled = cloud::ApplyLabelMap(*std::move(cloud), map, path.filename().string());
  if (!labeled.ok()) Fail(std::string(labeled.status().message()));
  return *std::move(labeled);
}

// Scores `label` on the validation clouds; adds the confusion to *pooled.
template <typename LabelFn>
nlohmann::json Score(const std::vector<cloud::LabeledCloud>& validate,
                     const std::vector<std::string>& names, eval::ConfusionMatrix* pooled,
                     LabelFn label) {
  eval::ConfusionMatrix total(names);
  double seconds = 0;
  nlohmann::json files = nlohmann::json::object();
  for (const cloud::LabeledCloud& item : validate) {
    const auto start = Clock::now();
    const std::vector<int32_t> predicted = label(item.cloud);
    const double elapsed = Since(start);
    seconds += elapsed;
    eval::ConfusionMatrix one(names);
    one.Add(item.labels, predicted);
    total.Merge(one);
    files[item.source] = {{"overall_accuracy", one.OverallAccuracy()},
                          {"macro_f1", one.MacroF1()},
                          {"points", item.labels.size()},
                          {"seconds", elapsed}};
  }
  pooled->Merge(total);
  nlohmann::json result = total.ToJson();
  result["files"] = files;
  result["seconds"]["infer"] = seconds / static_cast<double>(validate.size());
  return result;
}

struct Pooled {
  eval::ConfusionMatrix amn, forest_only, pointwise;
};

nlohmann::json RunSplit(const Args& args, const std::vector<std::string>& train_names,
                        const std::vector<std::string>& validate_names, const cloud::LabelMap& map,
                        Pooled* pooled) {
  std::vector<cloud::LabeledCloud> train, validate;
  for (const auto& name : train_names) train.push_back(Load(args, name, map));
  for (const auto& name : validate_names) validate.push_back(Load(args, name, map));
  const std::vector<std::string>& names = map.class_names();

  nlohmann::json out;
  out["split"] = {{"train", train_names}, {"validate", validate_names}};
  const auto amn_options = amn::Options::FromParameters(args.amn);
  if (!amn_options.ok()) Fail(std::string(amn_options.status().message()));
  auto start = Clock::now();
  const auto model = amn::Train(train, names, *amn_options);
  if (!model.ok()) Fail(std::string(model.status().message()));
  const double amn_train = Since(start);
  out["amn"] = Score(validate, names, &pooled->amn, [&](const cloud::PointCloud& cloud) {
    auto labeling = amn::Label(*model, cloud);
    if (!labeling.ok()) Fail(std::string(labeling.status().message()));
    return labeling->labels;
  });
  const amn::TrainingStats& stats = model->training();
  out["amn"]["seconds"]["train"] = amn_train;
  out["amn"]["reduction_ratio"] = stats.reduction_ratio;
  out["amn"]["training"] = {{"input_points", stats.input_points},
                            {"network_nodes", stats.network_nodes},
                            {"network_edges", stats.network_edges},
                            {"oracle_rounds", stats.oracle_rounds},
                            {"objective", stats.objective}};
  out["amn"]["parameters"] = amn_options->ToParameters();
  nlohmann::json edge_weights = nlohmann::json::object();
  for (int k = 0; k < model->num_classes(); ++k) {
    std::vector<float> row;
    for (Eigen::Index j = 0; j < model->edge_weights().cols(); ++j) {
      row.push_back(model->edge_weights()(k, j));
    }
    edge_weights[names[k]] = row;
  }
  out["amn"]["edge_weights"] = edge_weights;
  // Ablation: the AMN's node classifier alone (argmax of its forest votes).
  out["forest_only"] =
      Score(validate, names, &pooled->forest_only, [&](const cloud::PointCloud& cloud) {
        auto points = cloud::ReadPoints(cloud);
        if (!points.ok()) Fail(std::string(points.status().message()));
        const std::vector<uint32_t> finite = cloud::FiniteIndices(*points);
        cloud::Points kept;
        for (uint32_t i : finite) kept.push_back((*points)[i]);
        auto features = features::ComputeFeatures(kept, model->feature_options());
        if (!features.ok()) Fail(std::string(features.status().message()));
        const Eigen::MatrixXf votes = model->forest().Probabilities(*features);
        std::vector<int32_t> labels(points->size(), -1);
        for (size_t r = 0; r < finite.size(); ++r) {
          Eigen::Index best = 0;
          votes.row(static_cast<Eigen::Index>(r)).maxCoeff(&best);
          labels[finite[r]] = static_cast<int32_t>(best);
        }
        return labels;
      });

  if (args.with_pointwise) {
    const auto options = pointwise::Options::FromParameters(args.pointwise);
    if (!options.ok()) Fail(std::string(options.status().message()));
    start = Clock::now();
    const auto baseline = pointwise::Train(train, names, *options);
    if (!baseline.ok()) Fail(std::string(baseline.status().message()));
    const double pointwise_train = Since(start);
    out["pointwise"] =
        Score(validate, names, &pooled->pointwise, [&](const cloud::PointCloud& cloud) {
          auto labeling = pointwise::Label(*baseline, cloud);
          if (!labeling.ok()) Fail(std::string(labeling.status().message()));
          return labeling->labels;
        });
    out["pointwise"]["seconds"]["train"] = pointwise_train;
    out["pointwise"]["parameters"] = options->ToParameters();
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  const auto map = cloud::LabelMap::Load(args.label_map);
  if (!map.ok()) Fail(std::string(map.status().message()));
  const std::vector<std::string>& names = map->class_names();
  Pooled pooled{eval::ConfusionMatrix(names), eval::ConfusionMatrix(names),
                eval::ConfusionMatrix(names)};
  nlohmann::json out;
  if (!args.cross_validate) {
    out = RunSplit(args, args.train, args.validate, *map, &pooled);
  } else {
    // Three splits of the seven part-3 files, each validation pair with
    // wire and pole points; the pooled confusion sums all three.
    const std::vector<std::pair<std::vector<std::string>, std::vector<std::string>>> splits = {
        {{"aj", "ak", "al", "am", "an"}, {"ao", "ap"}},
        {{"ao", "ap", "aj", "al", "am"}, {"ak", "an"}},
        {{"ak", "al", "an", "ao", "ap"}, {"aj", "am"}}};
    out["splits"] = nlohmann::json::array();
    for (const auto& [train, validate] : splits) {
      out["splits"].push_back(RunSplit(args, train, validate, *map, &pooled));
    }
    out["pooled"]["amn"] = pooled.amn.ToJson();
    out["pooled"]["forest_only"] = pooled.forest_only.ToJson();
    if (args.with_pointwise) out["pooled"]["pointwise"] = pooled.pointwise.ToJson();
  }
  std::cout << out.dump(2) << "\n";
  return 0;
}
