#include "core/rgbd/evaluation.h"

#include <chrono>
#include <cstdio>

#include "absl/strings/str_cat.h"

namespace percept::rgbd {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void AddStages(StageSeconds* sum, const StageSeconds& s) {
  sum->holes += s.holes;
  sum->slic += s.slic;
  sum->features += s.features;
  sum->words += s.words;
  sum->energy += s.energy;
  sum->inference += s.inference;
}

void Average(TableRow* row, double seconds) {
  if (row->frames == 0) return;
  const double n = row->frames;
  row->seconds_per_frame = seconds / n;
  StageSeconds& s = row->stages;
  for (double* v : {&s.holes, &s.slic, &s.features, &s.words, &s.energy, &s.inference}) *v /= n;
}

}  // namespace

std::vector<MrfSetting> PaperSettings() {
  std::vector<MrfSetting> out;
  for (auto [name, r] : {std::pair{"MRF strong regul. (1.0)", 1.0},
                         {"MRF weak regul. (0.2)", 0.2},
                         {"MRF no regul. (0)", 0.0}}) {
    MrfWeights w;
    w.normals = w.depth = r;
    out.push_back({name, w});
  }
  return out;
}

absl::StatusOr<TableRow> EvaluateGeometric(const std::vector<LabeledFrame>& frames,
                                           const GeometricOptions& options, std::string name,
                                           const CancelToken& cancel) {
  TableRow row;
  row.name = std::move(name);
  double seconds = 0;
  for (const auto& f : frames) {
    const auto t = Clock::now();
    auto r = SegmentGeometric(f.frame, options, cancel);
    seconds += Since(t);
    if (!r.ok())
      return absl::Status(r.status().code(), absl::StrCat(f.source, ": ", r.status().message()));
    row.matrix.Add(f.truth, r->labels);
    ++row.frames;
  }
  Average(&row, seconds);
  return row;
}

absl::StatusOr<std::vector<TableRow>> CrossValidateMrf(const std::vector<LabeledFrame>& frames,
                                                       const MrfOptions& options,
                                                       const std::vector<MrfSetting>& settings,
                                                       int folds, const JobContext& job) {
  if (folds < 2 || static_cast<size_t>(folds) > frames.size()) {
    return absl::InvalidArgumentError(absl::StrCat("folds: ", folds, " for ", frames.size(),
                                                   " frames (need 2 <= folds <= frames)"));
  }
  std::vector<TableRow> rows(settings.size());
  std::vector<double> seconds(settings.size(), 0);
  for (size_t s = 0; s < settings.size(); ++s) rows[s].name = settings[s].name;
  const size_t n = frames.size();
  for (int k = 0; k < folds; ++k) {
    const size_t begin = n * k / folds, end = n * (k + 1) / folds;
    std::vector<LabeledFrame> train;
    for (size_t i = 0; i < n; ++i) {
      if (i < begin || i >= end) train.push_back(frames[i]);
    }
    auto model = TrainMrf(train, options, {job.cancel, {}});
    if (!model.ok()) return model.status();
    std::vector<MrfWeights> weights;
    for (const auto& s : settings) weights.push_back(s.weights.value_or(model->options.weights));
    for (size_t i = begin; i < end; ++i) {
      auto labeled = LabelMrfSweep(*model, frames[i].frame, weights, job.cancel);
      if (!labeled.ok()) return labeled.status();
      for (size_t s = 0; s < settings.size(); ++s) {
        const MrfLabeling& l = (*labeled)[s];
        rows[s].matrix.Add(frames[i].truth, l.labels);
        ++rows[s].frames;
        // Shared stages count for every setting; energy and inference are its own.
        AddStages(&rows[s].stages, l.seconds);
        seconds[s] += l.seconds.Total();
      }
    }
    job.Report("cross-validation", static_cast<double>(k + 1) / folds,
               absl::StrCat("fold ", k + 1, " of ", folds));
  }
  for (size_t s = 0; s < settings.size(); ++s) Average(&rows[s], seconds[s]);
  return rows;
}

nlohmann::json RowJson(const TableRow& row) {
  nlohmann::json j;
  for (int k = 0; k < kNumClasses; ++k) {
    const auto s = row.matrix.Scores(k);
    j["precision"][kClassNames[k]] = s.precision;
    j["recall"][kClassNames[k]] = s.recall;
    j["support"][kClassNames[k]] = s.support;
  }
  j["overall"] = row.matrix.OverallAccuracy();
  j["frames"] = row.frames;
  j["seconds_per_frame"] = row.seconds_per_frame;
  const StageSeconds& s = row.stages;
  j["stages"] = {{"holes", s.holes}, {"slic", s.slic},     {"features", s.features},
                 {"words", s.words}, {"energy", s.energy}, {"inference", s.inference}};
  return j;
}

std::string TableText(const std::string& title, const std::vector<TableRow>& rows) {
  std::string out = absl::StrCat(title, "\n");
  char line[256];
  std::snprintf(line, sizeof line, "%-30s %-23s %-23s %7s\n", "", "precision (%)", "recall (%)",
                "overall");
  out += line;
  std::snprintf(line, sizeof line, "%-30s %7s %7s %7s %7s %7s %7s\n", "algorithm", "walls",
                "ground", "objects", "walls", "ground", "objects");
  out += line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%-30s", r.name.c_str());
    out += line;
    for (int k = 0; k < kNumClasses; ++k) {
      std::snprintf(line, sizeof line, " %7.1f", 100 * r.matrix.Scores(k).precision);
      out += line;
    }
    for (int k = 0; k < kNumClasses; ++k) {
      std::snprintf(line, sizeof line, " %7.1f", 100 * r.matrix.Scores(k).recall);
      out += line;
    }
    std::snprintf(line, sizeof line, " %7.1f\n", 100 * r.matrix.OverallAccuracy());
    out += line;
  }
  return out;
}

}  // namespace percept::rgbd
