// percept eval rgbd: the rgbd-mrf paper's Table I, computed locally (no
// server): the geometric baseline and the MRF under k-fold cross-validation
// for the paper's three regularization settings, on simulated indoor rooms
// and optionally on the mOSD tabletop scenes; --improved adds one row per
// improvement of the paper's section V and one with all of them.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "clients/cli/commands.h"
#include "core/rgbd/datasets.h"
#include "core/rgbd/evaluation.h"
#include "core/rgbd/params.h"

namespace percept::cli {
namespace {

// Test frames are seeds 700001.. (docs, acceptance); validation frames,
// for choosing options, 800001.. (--validation; disjoint, as are the stage
// benchmark's training seeds 710001..710008).
constexpr uint64_t kTestFirstSeed = 700001;
constexpr uint64_t kValidationFirstSeed = 800001;

struct EvalRgbdOptions {
  int sim = 40;
  uint64_t first_seed = kTestFirstSeed;
  int folds = 5;
  std::string mosd;
  bool improved = false;
  bool json = false;
  bool validation = false;
  std::string only;
  std::vector<std::string> params;
};

struct Variant {
  std::string name;
  rgbd::MrfOptions options;
};

std::vector<Variant> Improvements(const rgbd::MrfOptions& base) {
  std::vector<Variant> out;
  auto add = [&](std::string name, auto edit) {
    Variant v{std::move(name), base};
    edit(v.options);
    out.push_back(std::move(v));
  };
  add("+ SLIC in metres", [](auto& o) { o.slic.metric = true; });
  add("+ 3D neighbourhoods", [](auto& o) { o.neighbours_3d = true; });
  add("+ world positions", [](auto& o) { o.world_positions = true; });
  add("+ height-aware edges", [](auto& o) { o.height_edges = true; });
  add("MRF, all improvements", [](auto& o) {
    o.slic.metric = o.neighbours_3d = o.world_positions = o.height_edges = o.learn_weights = true;
  });
  // Beyond the paper: the geometric baseline's label as a unary cue, then
  // the recall operating point (object_bias 32 on regions the baseline calls
  // object, the smallest of 4, 8, 16, 32, 64 reaching the baseline's object
  // recall on the validation seeds) with the pixel refinement.
  auto all_and_cue = [](rgbd::MrfOptions& o) {
    o.slic.metric = o.neighbours_3d = o.world_positions = o.height_edges = o.learn_weights = true;
    o.baseline_cue = true;
  };
  add("MRF, all + baseline cue", all_and_cue);
  add("MRF, all + cue + refinement", [&all_and_cue](auto& o) {
    all_and_cue(o);
    o.refine_from_baseline = true;
    o.object_bias = 32;
  });
  return out;
}

// Baseline, the paper's three MRF rows and (improved) the variants.
absl::StatusOr<std::vector<rgbd::TableRow>> Table(const std::vector<rgbd::LabeledFrame>& frames,
                                                  const rgbd::GeometricOptions& geometric,
                                                  const rgbd::MrfOptions& mrf,
                                                  const rgbd::OptionMap& params,
                                                  const EvalRgbdOptions& o) {
  std::vector<rgbd::TableRow> rows;
  auto baseline = rgbd::EvaluateGeometric(frames, geometric, "Baseline (geometric)");
  if (!baseline.ok()) return baseline.status();
  rows.push_back(*std::move(baseline));
  std::vector<rgbd::MrfSetting> settings;
  for (const auto& s : rgbd::PaperSettings()) {
    if (s.name.find(o.only) != std::string::npos) settings.push_back(s);
  }
  if (!settings.empty()) {
    auto paper = rgbd::CrossValidateMrf(frames, mrf, settings, o.folds);
    if (!paper.ok()) return paper.status();
    for (auto& r : *paper) rows.push_back(std::move(r));
  }
  if (o.improved) {
    for (auto& v : Improvements(mrf)) {
      if (v.name.find(o.only) == std::string::npos) continue;
      // --param overrides the variant's own choices too.
      if (auto st = rgbd::SetMrfOptions(params, &v.options); !st.ok()) {
        return absl::InvalidArgumentError(absl::StrCat(v.name, ": ", st.message()));
      }
      std::cerr << "eval rgbd: " << v.name << "\n";
      auto r = rgbd::CrossValidateMrf(frames, v.options, {{v.name, std::nullopt}}, o.folds);
      if (!r.ok()) return r.status();
      rows.push_back(std::move(r->front()));
    }
  }
  return rows;
}

nlohmann::json RowsJson(const std::vector<rgbd::TableRow>& rows) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json row = rgbd::RowJson(r);
    row["name"] = r.name;
    j.push_back(row);
  }
  return j;
}

int EvalRgbd(const EvalRgbdOptions& o) {
  rgbd::OptionMap params;
  for (const auto& p : o.params) {
    const auto eq = p.find('=');
    if (eq == std::string::npos) return UsageError(absl::StrCat("--param ", p, ": KEY=VALUE"));
    params[p.substr(0, eq)] = p.substr(eq + 1);
  }
  const uint64_t first_seed = o.validation ? kValidationFirstSeed : o.first_seed;
  rgbd::MrfOptions mrf;
  if (auto st = rgbd::SetMrfOptions(params, &mrf); !st.ok()) return UsageError(st.message());
  nlohmann::json out;
  if (o.sim > 0) {
    std::vector<rgbd::LabeledFrame> frames;
    for (int k = 0; k < o.sim; ++k) {
      auto f = rgbd::SimRoomFrame(first_seed + k);
      if (!f.ok()) return Fail(f.status());
      frames.push_back(*std::move(f));
    }
    auto rows = Table(frames, {}, mrf, params, o);
    if (!rows.ok()) return Fail(rows.status());
    out["sim"] = {{"frames", o.sim},
                  {"first_seed", first_seed},
                  {"folds", o.folds},
                  {"rows", RowsJson(*rows)}};
    if (!o.json) {
      std::cout << rgbd::TableText(
                       absl::StrCat("Simulated rooms (", o.sim, " frames, seeds ", first_seed,
                                    "..; MRF: ", o.folds, "-fold cross-validation)"),
                       *rows)
                << "\n";
    }
  }
  if (!o.mosd.empty()) {
    std::vector<rgbd::LabeledFrame> frames;
    std::vector<std::string> paths;
    for (const auto& e : std::filesystem::directory_iterator(o.mosd)) {
      if (e.path().extension() == ".pcd") paths.push_back(e.path().string());
    }
    std::sort(paths.begin(), paths.end());
    if (paths.empty()) return Fail(absl::NotFoundError(absl::StrCat("no .pcd in ", o.mosd)));
    for (const auto& p : paths) {
      auto f = rgbd::MosdFrame(p);
      if (!f.ok()) return Fail(f.status());
      frames.push_back(*std::move(f));
    }
    // Camera-frame clouds: no calibrated ground; the table is found per frame below the camera.
    rgbd::GeometricOptions geometric;
    geometric.estimate_ground = true;
    geometric.up = {0, -1, 0};
    rgbd::MrfOptions tabletop = mrf;
    tabletop.up = {0, -1, 0};
    EvalRgbdOptions no_improved = o;
    no_improved.improved = false;
    auto rows = Table(frames, geometric, tabletop, params, no_improved);
    if (!rows.ok()) return Fail(rows.status());
    out["mosd"] = {{"frames", frames.size()}, {"folds", o.folds}, {"rows", RowsJson(*rows)}};
    if (!o.json) {
      std::cout << rgbd::TableText(absl::StrCat("mOSD (", frames.size(),
                                                " scenes; table = ground, objects = object)"),
                                   *rows)
                << "\n";
    }
  }
  if (o.json) std::cout << out.dump(2) << "\n";
  return kOk;
}

}  // namespace

void AddEvalRgbdCommand(CLI::App& eval, Action& action) {
  auto o = std::make_shared<EvalRgbdOptions>();
  CLI::App* cmd = eval.add_subcommand("rgbd", "Table I of the rgbd-mrf paper, computed locally");
  cmd->footer(
      "Labels simulated indoor rooms (core/sim room + Kinect; furniture counts as object) with "
      "the geometric baseline and the MRF (k-fold cross-validation, regularization 1.0, 0.2 and "
      "0), and with --mosd the mOSD scenes (table = ground). Prints pixel-wise precision and "
      "recall per class and the overall pixel accuracy; --json: one JSON object {sim, mosd} "
      "with rows {name, precision, recall, support, overall, frames, seconds_per_frame, "
      "stages}. --param KEY=VALUE sets MRF options (core/rgbd/params.h).");
  cmd->add_option("--sim", o->sim, "Simulated frames (0: none)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--first-seed", o->first_seed, "Seed of the first simulated frame");
  cmd->add_flag("--validation", o->validation,
                "Validation frames (seeds 800001..) instead of the test frames: tune here");
  cmd->add_option("--only", o->only, "Only the MRF rows whose name contains this");
  cmd->add_option("--folds", o->folds, "Cross-validation folds")->check(CLI::Range(2, 100));
  cmd->add_option("--mosd", o->mosd, "Folder of mOSD learnN.pcd scenes");
  cmd->add_flag("--improved", o->improved, "Add the section V improvements (simulated rooms)");
  cmd->add_option("--param", o->params, "MRF option KEY=VALUE")->expected(1, -1);
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o, &action] { action = [o] { return EvalRgbd(*o); }; });
}

}  // namespace percept::cli
