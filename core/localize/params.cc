#include "core/localize/params.h"

#include <cmath>
#include <functional>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace percept::localize {
namespace {

// One key: how to read it from text and write it back.
struct Entry {
  std::string key;
  std::function<bool(const std::string&)> set;
  std::function<std::string()> get;
};

Entry Double(const std::string& key, double* field) {
  return {key,
          [field](const std::string& v) {
            if (v == "nan") return *field = std::nan(""), true;
            return absl::SimpleAtod(v, field);
          },
          [field] { return std::isnan(*field) ? "nan" : absl::StrFormat("%.17g", *field); }};
}

Entry Int(const std::string& key, int* field) {
  return {key, [field](const std::string& v) { return absl::SimpleAtoi(v, field); },
          [field] { return absl::StrCat(*field); }};
}

Entry Bool(const std::string& key, bool* field) {
  return {key,
          [field](const std::string& v) {
            if (v == "true" || v == "1") return *field = true, true;
            if (v == "false" || v == "0") return *field = false, true;
            return false;
          },
          [field] { return std::string(*field ? "true" : "false"); }};
}

std::vector<Entry> LocalizeEntries(LocalizeOptions* o) {
  DetectOptions* d = &o->detect;
  Entry grouping{"grouping",
                 [d](const std::string& v) {
                   if (v == "opencv") return d->grouping = Grouping::kOpenCv, true;
                   if (v == "area") return d->grouping = Grouping::kArea, true;
                   if (v == "mode") return d->grouping = Grouping::kMode, true;
                   return false;
                 },
                 [d] {
                   return std::string(d->grouping == Grouping::kArea   ? "area"
                                      : d->grouping == Grouping::kMode ? "mode"
                                                                       : "opencv");
                 }};
  return {Double("scale_factor", &o->detect.scale_factor),
          Int("min_neighbors", &o->detect.min_neighbors),
          grouping,
          Int("max_stages", &o->detect.max_stages),
          Double("joint_overlap", &o->detect.joint_overlap),
          Bool("joint_rows_only", &o->detect.joint_rows_only),
          Bool("dense", &o->detect.dense),
          Bool("joint_per_window", &o->detect.joint_per_window),
          Bool("joint_similar", &o->detect.joint_similar),
          Int("detect_threads", &o->detect.threads),
          Int("localize_threads", &o->threads),
          Double("depth_margin", &o->depth_margin),
          Double("max_slide", &o->max_slide),
          Double("floor_height", &o->floor_height),
          Int("yaw_starts", &o->yaw_starts),
          Int("refined_starts", &o->refined_starts),
          Int("coarse_points", &o->coarse_points),
          Int("coarse_survivors", &o->coarse_survivors),
          Int("coarse_prune_after", &o->coarse_prune_after),
          Int("polish_turns", &o->polish_turns),
          Double("polish_shift", &o->polish_shift),
          Int("polish_rounds", &o->polish_rounds),
          Int("polish_iterations", &o->polish_iterations),
          Double("verify_min_fitness", &o->verify_min_fitness),
          Double("verify_max_free_space", &o->verify_max_free_space),
          Double("merge_distance", &o->merge_distance),
          Double("same_object_share", &o->same_object_share),
          Bool("localize", &o->localize),
          Int("coarse_iterations", &o->coarse.iterations),
          Int("fine_iterations", &o->fine.iterations),
          Bool("fine_point_to_plane", &o->fine.point_to_plane),
          Int("gas_samples", &o->gas.samples),
          Int("gas_t_max", &o->gas.t_max),
          Double("layer_gap", &o->layer_gap),
          Bool("start_at_visible", &o->start_at_visible),
          Double("free_space_weight", &o->free_space_weight),
          Double("free_space_margin", &o->free_space_margin),
          Int("free_space_window", &o->free_space_window)};
}

std::vector<Entry> TrainEntries(LocalizerTrainOptions* o) {
  TrainOptions* c = &o->cascade;
  Entry criterion{"criterion",
                  [c](const std::string& v) {
                    if (v == "squared_error")
                      return c->criterion = SplitCriterion::kSquaredError, true;
                    if (v == "misclassification")
                      return c->criterion = SplitCriterion::kMisclassification, true;
                    return false;
                  },
                  [c] {
                    return std::string(c->criterion == SplitCriterion::kSquaredError
                                           ? "squared_error"
                                           : "misclassification");
                  }};
  Entry seed{"seed",
             [c](const std::string& v) {
               uint64_t s = 0;
               if (!absl::SimpleAtoi(v, &s)) return false;
               c->seed = s;
               return true;
             },
             [c] { return absl::StrCat(c->seed); }};
  return {Int("stages", &c->max_stages),
          Int("features_per_stage", &c->features_per_stage),
          Int("splits", &c->splits),
          Double("min_hit_rate", &c->min_hit_rate),
          Double("max_false_alarm", &c->max_false_alarm),
          Int("max_trees_per_stage", &c->max_trees_per_stage),
          Double("negatives_per_positive", &c->negatives_per_positive),
          criterion,
          Bool("tilted", &c->tilted),
          Int("threads", &c->threads),
          seed,
          Bool("mirror", &o->mirror),
          Double("model_voxel", &o->model_voxel)};
}

absl::Status Apply(const OptionMap& values, std::vector<Entry> entries) {
  for (const auto& [key, value] : values) {
    const Entry* found = nullptr;
    for (const Entry& e : entries)
      if (e.key == key) found = &e;
    if (found == nullptr) {
      std::vector<std::string> keys;
      for (const Entry& e : entries) keys.push_back(e.key);
      return absl::InvalidArgumentError(
          absl::StrCat("unknown key '", key, "'; valid keys: ", absl::StrJoin(keys, " ")));
    }
    if (!found->set(value))
      return absl::InvalidArgumentError(absl::StrCat(key, ": malformed value '", value, "'"));
  }
  return absl::OkStatus();
}

OptionMap Collect(const std::vector<Entry>& entries) {
  OptionMap out;
  for (const Entry& e : entries) out[e.key] = e.get();
  return out;
}

}  // namespace

absl::Status SetLocalizeOptions(const OptionMap& values, LocalizeOptions* options) {
  if (absl::Status s = Apply(values, LocalizeEntries(options)); !s.ok()) return s;
  return options->Validate();
}

absl::Status SetTrainOptions(const OptionMap& values, LocalizerTrainOptions* options) {
  if (absl::Status s = Apply(values, TrainEntries(options)); !s.ok()) return s;
  return options->Validate();
}

OptionMap LocalizeOptionsMap(const LocalizeOptions& options) {
  LocalizeOptions copy = options;
  return Collect(LocalizeEntries(&copy));
}

OptionMap TrainOptionsMap(const LocalizerTrainOptions& options) {
  LocalizerTrainOptions copy = options;
  return Collect(TrainEntries(&copy));
}

void SplitOptions(const OptionMap& values, OptionMap* localize, OptionMap* rest) {
  LocalizeOptions probe;
  const OptionMap known = LocalizeOptionsMap(probe);
  for (const auto& [key, value] : values) (known.count(key) ? *localize : *rest)[key] = value;
}

}  // namespace percept::localize
