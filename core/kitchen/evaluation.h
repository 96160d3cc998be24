// Scoring of kitchen semantic maps against simulated ground truth: the
// kitchen CRF paper's Table IV (precision, recall, F1 per label, their macro
// averages and the item accuracy of each of the three CRFs) plus fixture and
// hinge scores; and the whole protocol - train on simulated kitchens, map and
// score held-out ones - that `percept eval kitchen` and percept_kitchen_eval
// run.
//
// Items are the grown regions; an item's truth is the majority class of its
// points (MajorityClass). Horizontal items score floor / table / ceiling;
// vertical items wall / furniture (the level-1 decision); vertical items the
// map calls furniture whose truth is a furniture class score cupboard /
// drawer / appliance / side. A detected fixture is correct when a visible
// ground-truth fixture (>= 10 scan points) of its kind lies within 5 cm;
// recall is over the visible ones. Hinges are scored per visible door
// (>= 100 points): the region whose points are mostly the door's must carry a
// hinge; its side must equal the truth's, and the axis lie within 3 cm of the
// true axis (parallel within 8 degrees).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/eval/confusion.h"
#include "core/kitchen/semantic_map.h"
#include "core/kitchen/sim_kitchens.h"

namespace percept::kitchen {

struct KitchenScores {
  eval::ConfusionMatrix horizontal{HorizontalLabels()}, vertical{VerticalLabels()},
      furniture{FurnitureLabels()};
  int handles_truth = 0, handles_recalled = 0, handles_found = 0, handles_correct = 0;
  int knobs_truth = 0, knobs_recalled = 0, knobs_found = 0, knobs_correct = 0;
  int doors_truth = 0, doors_scored = 0, side_right = 0, axis_within = 0;
  double axis_error_sum = 0;  // Metres, over the scored doors.
  std::vector<std::string> warnings;
  // Why each missed visible fixture and each visible door without a hinge
  // was missed, one line each ("seed 6 door 123: ..."); for --explain.
  std::vector<std::string> misses;
  double map_seconds = 0;  // Summed over the scans.
  int scans = 0;

  double FixturePrecision() const;
  double FixtureRecall() const;
  // Shares of the visible doors (a door without a hinge counts as wrong)
  // whose hinge side is right, and whose axis lies within 3 cm.
  double HingeSideRight() const;
  double HingeAxisWithin() const;
};

// Adds one mapped scan. `data`: the scan's points and per-point map classes
// (ToTrainingScan), `map`: BuildMap's result on data.points.
absl::Status ScoreMap(const KitchenScan& scan, const TrainingScan& data, const SemanticMap& map,
                      KitchenScores* scores);

// The region whose points are mostly (more than half) the object `instance`'s
// and that holds most of them; -1 for none.
int RegionOfInstance(const std::vector<int32_t>& instance, const SemanticMap& map, int32_t object);

// One CRF's table: ConfusionMatrix::ToJson plus macro_precision,
// macro_recall, macro_f1_mean (over labels with support), item_accuracy, items.
nlohmann::json TableJson(const eval::ConfusionMatrix& m);
// {horizontal, vertical, furniture, fixtures, hinges, warnings, scans, mean_map_seconds}.
nlohmann::json ScoresJson(const KitchenScores& s);
// Table IV as text (one block per CRF), then the fixture and hinge lines.
std::string ScoresText(const KitchenScores& s);

// The evaluation protocol on simulated kitchens (sim_kitchens.h).
struct SimulatedEvalOptions {
  int train = 10;                   // Training kitchens, seeds first_train_seed...
  int test = 5;                     // Test kitchens, seeds first_test_seed...
  uint64_t first_train_seed = 1;    // Choices are made on these,
  uint64_t first_test_seed = 1001;  // never on these.
  double fine_step_deg = 0.14;      // SimulateKitchen's scan steps.
  double wide_step_deg = 0.3;
  sim::KitchenOptions kitchen;
  MapOptions map;
  absl::Status Validate() const;
};

using EvalProgress = std::function<void(const std::string& message)>;

absl::StatusOr<KitchenModel> TrainOnSimulatedKitchens(const SimulatedEvalOptions& options,
                                                      const EvalProgress& progress = {});

// Called with each test scan, its training form and its map (pictures, exports).
using MapObserver =
    std::function<void(int index, const KitchenScan&, const TrainingScan&, const SemanticMap&)>;

absl::StatusOr<KitchenScores> EvaluateOnSimulatedKitchens(const KitchenModel& model,
                                                          const SimulatedEvalOptions& options,
                                                          const MapObserver& observer = {},
                                                          const EvalProgress& progress = {});

}  // namespace percept::kitchen
