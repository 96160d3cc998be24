// percept eval kitchen: the kitchen CRF paper's Table IV (precision, recall
// and F1 per label, macro averages and item accuracy of the horizontal,
// vertical and furniture CRFs) plus fixture and hinge scores, computed
// locally (no server) by core/kitchen/evaluation.h: train on simulated
// kitchens (seeds 1..), map and score held-out ones (seeds 1001..) - or
// score a saved model (--model-in, as percept_kitchen_eval --model-out or
// `percept models export` of a kitchen_crf model's params write it).
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <pcl/console/print.h>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "clients/cli/commands.h"
#include "core/kitchen/evaluation.h"

namespace percept::cli {
namespace {

struct EvalKitchenOptions {
  kitchen::SimulatedEvalOptions eval;
  std::vector<std::string> params;
  std::string model_in, model_out;
  bool json = false;
  bool quiet = false;
  bool explain = false;
};

absl::StatusOr<kitchen::KitchenModel> ReadModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  std::stringstream bytes;
  bytes << in.rdbuf();
  v1::KitchenCrfParams params;
  if (!params.ParseFromString(bytes.str()))
    return absl::InvalidArgumentError(absl::StrCat(path, ": not a KitchenCrfParams message"));
  auto model = kitchen::KitchenModel::FromProto(params);
  if (!model.ok())
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", model.status().message()));
  return model;
}

int EvalKitchen(EvalKitchenOptions o) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  std::map<std::string, std::string> params;
  for (const auto& p : o.params) {
    const auto eq = p.find('=');
    if (eq == std::string::npos) return UsageError(absl::StrCat("--param ", p, ": KEY=VALUE"));
    params[p.substr(0, eq)] = p.substr(eq + 1);
  }
  auto map_options = kitchen::MapOptions::FromParameters(params);
  if (!map_options.ok()) return UsageError(map_options.status().message());
  o.eval.map = *map_options;
  if (auto s = o.eval.Validate(); !s.ok()) return UsageError(s.message());
  kitchen::EvalProgress progress;
  if (!o.quiet) progress = [](const std::string& m) { std::cerr << "eval kitchen: " << m << "\n"; };
  absl::StatusOr<kitchen::KitchenModel> model =
      o.model_in.empty() ? kitchen::TrainOnSimulatedKitchens(o.eval, progress)
                         : ReadModel(o.model_in);
  if (!model.ok()) return Fail(model.status());
  if (!o.model_out.empty()) {
    v1::KitchenCrfParams p;
    model->ToProto(&p);
    std::ofstream out(o.model_out, std::ios::binary);
    if (!(out << p.SerializeAsString()))
      return Fail(absl::InternalError(absl::StrCat("cannot write ", o.model_out)));
  }
  auto scores = kitchen::EvaluateOnSimulatedKitchens(*model, o.eval, {}, progress);
  if (!scores.ok()) return Fail(scores.status());
  if (o.json) {
    nlohmann::json j = kitchen::ScoresJson(*scores);
    j["training"] = {{"scans", model->training_scans},
                     {"regions", model->training_regions},
                     {"first_seed", o.model_in.empty() ? o.eval.first_train_seed : 0},
                     {"model_in", o.model_in}};
    j["first_test_seed"] = o.eval.first_test_seed;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << kitchen::ScoresText(*scores);
  }
  if (o.explain) {
    for (const auto& line : scores->misses) std::cerr << "missed: " << line << "\n";
  }
  return kOk;
}

}  // namespace

void AddEvalKitchenCommand(CLI::App& eval, Action& action) {
  auto o = std::make_shared<EvalKitchenOptions>();
  CLI::App* cmd =
      eval.add_subcommand("kitchen", "Table IV of the kitchen CRF paper, computed locally");
  cmd->footer(
      "Simulates kitchens (core/sim, several registered laser scans each), trains the three CRFs "
      "on seeds --first-train-seed.. (or reads --model-in), maps held-out kitchens (seeds "
      "--first-test-seed..) and scores them: items are the grown regions, an item's truth the "
      "majority class of its points. Prints Table IV (precision, recall, F1 per label, macro, "
      "item accuracy per CRF), fixture precision / recall (a fixture within 5 cm of a visible "
      "one of its kind) and hinge side / axis (within 3 cm) scores; --json: one JSON object "
      "{horizontal, vertical, furniture, fixtures, hinges, warnings, scans, mean_map_seconds, "
      "training, first_test_seed}. --param KEY=VALUE sets map options (planes.coarse_cell, "
      "regions.stopper_radius, crf.l2, ...) for training.");
  cmd->add_option("--train", o->eval.train, "Training kitchens")->check(CLI::Range(1, 100));
  cmd->add_option("--test", o->eval.test, "Test kitchens")->check(CLI::Range(1, 100));
  cmd->add_option("--first-train-seed", o->eval.first_train_seed, "Seed of the first")
      ->capture_default_str();
  cmd->add_option("--first-test-seed", o->eval.first_test_seed, "Seed of the first")
      ->capture_default_str();
  cmd->add_option("--units", o->eval.kitchen.units, "Floor units per kitchen")
      ->check(CLI::Range(2, 10));
  cmd->add_option("--fine-step", o->eval.fine_step_deg, "Close sweeps' step, degrees")
      ->capture_default_str();
  cmd->add_option("--wide-step", o->eval.wide_step_deg, "Wide scans' step, degrees")
      ->capture_default_str();
  cmd->add_option("--param", o->params, "Map option KEY=VALUE")->expected(1, -1);
  cmd->add_option("--model-in", o->model_in, "Score this saved KitchenCrfParams, no training");
  cmd->add_option("--model-out", o->model_out, "Write the trained model's KitchenCrfParams");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_flag("--explain", o->explain,
                "On stderr, why each missed fixture and each door without a hinge was missed");
  cmd->callback([o, &action] { action = [o] { return EvalKitchen(*o); }; });
}

}  // namespace percept::cli
