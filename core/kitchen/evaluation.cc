#include "core/kitchen/evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/cloud/point_cloud.h"

namespace percept::kitchen {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double Share(int a, int b) { return b ? static_cast<double>(a) / b : 0.0; }

int IndexIn(const std::vector<std::string>& v, const std::string& s) {
  auto it = std::find(v.begin(), v.end(), s);
  return it == v.end() ? -1 : static_cast<int>(it - v.begin());
}

constexpr double kFixtureMatchDistance = 0.05;  // Metres.
constexpr int kVisibleFixturePoints = 10;
constexpr int kVisibleDoorPoints = 100;
constexpr float kAxisWithin = 0.03f;          // Metres.
constexpr float kAxisParallelCos = 0.99027f;  // cos 8 degrees.

void ScoreItems(const TrainingScan& data, const SemanticMap& map, KitchenScores* s) {
  for (const MapRegion& m : map.regions) {
    const int c = MajorityClass(m.region, data.classes);
    const std::string truth = c >= 0 ? MapClasses()[c] : "";
    if (m.region.orientation == Orientation::kHorizontal) {
      const int t = IndexIn(HorizontalLabels(), truth);
      if (t >= 0) s->horizontal.Add(t, IndexIn(HorizontalLabels(), m.label));
      continue;
    }
    const bool furniture_truth = IndexIn(FurnitureLabels(), truth) >= 0;
    const int t = truth == "wall" ? 0 : furniture_truth ? 1 : -1;
    const std::string level1 = m.level == Level::kFurniture ? "furniture" : m.label;
    if (t >= 0) s->vertical.Add(t, IndexIn(VerticalLabels(), level1));
    if (furniture_truth && m.level == Level::kFurniture) {
      s->furniture.Add(IndexIn(FurnitureLabels(), truth), IndexIn(FurnitureLabels(), m.label));
      if (truth != m.label) {
        std::string features;
        for (double x : m.features)
          absl::StrAppend(&features, features.empty() ? "" : " ", absl::StrFormat("%.2f", x));
        s->misses.push_back(absl::StrFormat(
            "%s %s region %d (%zu points) called %s; features %s", data.source, truth,
            static_cast<int>(&m - map.regions.data()), m.region.points.size(), m.label, features));
      }
    }
  }
}

// What became of the object `id`'s front: no region of its own, or the
// region's label and level.
std::string FrontFate(const std::vector<int32_t>& instance, const SemanticMap& map, int32_t id,
                      int region) {
  if (region < 0) {
    // The region holding most of its points, if any.
    int most = -1;
    size_t most_count = 0;
    for (size_t r = 0; r < map.regions.size(); ++r) {
      size_t count = 0;
      for (uint32_t i : map.regions[r].region.points) count += instance[i] == id;
      if (count > most_count) {
        most_count = count;
        most = static_cast<int>(r);
      }
    }
    if (most < 0) return "its front is in no region";
    const MapRegion& m = map.regions[most];
    return absl::StrFormat(
        "its front has no region of its own (%zu of its points are %.0f%% of "
        "region %d, labeled '%s')",
        most_count, 100.0 * most_count / m.region.points.size(), most, m.label);
  }
  const MapRegion& m = map.regions[region];
  return absl::StrFormat("front region %d labeled '%s'%s", region, m.label,
                         m.level == Level::kFurniture ? " (furniture)" : " (not furniture)");
}

void ScoreFixtures(const KitchenScan& scan, const std::string& source,
                   const std::vector<int32_t>& instance, const std::map<int32_t, int>& points_of,
                   const SemanticMap& map, KitchenScores* s) {
  auto count = [&](int32_t id) {
    const auto it = points_of.find(id);
    return it == points_of.end() ? 0 : it->second;
  };
  std::vector<const sim::Fixture*> visible;
  for (const auto& f : scan.scene.fixtures) {
    if (count(f.instance) >= kVisibleFixturePoints) visible.push_back(&f);
  }
  std::set<const sim::Fixture*> recalled;
  for (const DetectedFixture& d : map.fixtures) {
    const bool handle = d.kind == DetectedFixture::Kind::kHandle;
    const sim::Fixture* best = nullptr;
    double best_d = kFixtureMatchDistance;
    for (const auto* f : visible) {
      if ((f->kind == sim::Fixture::Kind::kHandle) != handle) continue;
      const double dist = (f->position.cast<float>() - d.position).norm();
      if (dist < best_d) {
        best_d = dist;
        best = f;
      }
    }
    (handle ? s->handles_found : s->knobs_found)++;
    if (best) {
      (handle ? s->handles_correct : s->knobs_correct)++;
      recalled.insert(best);
      continue;
    }
    int32_t on = -1;  // The object most of the detection's points belong to.
    std::map<int32_t, int> votes;
    for (uint32_t i : d.points) {
      if (i < instance.size()) ++votes[instance[i]];
    }
    for (const auto& [id, n] : votes) {
      if (on < 0 || n > votes[on]) on = id;
    }
    s->misses.push_back(absl::StrFormat(
        "%s false %s (size %.2f m, %zu points, mostly of object %d) on region %d labeled '%s'",
        source, handle ? "handle" : "knob", d.size, d.points.size(), on, d.region,
        d.region >= 0 && d.region < static_cast<int>(map.regions.size())
            ? map.regions[d.region].label
            : ""));
  }
  for (const auto* f : visible) {
    const bool handle = f->kind == sim::Fixture::Kind::kHandle;
    (handle ? s->handles_truth : s->knobs_truth)++;
    if (recalled.count(f)) {
      (handle ? s->handles_recalled : s->knobs_recalled)++;
      continue;
    }
    const int region = RegionOfInstance(instance, map, f->parent);
    std::string why = FrontFate(instance, map, f->parent, region);
    double nearest = 1e9;
    for (const DetectedFixture& d : map.fixtures)
      nearest =
          std::min(nearest, static_cast<double>((f->position.cast<float>() - d.position).norm()));
    s->misses.push_back(absl::StrFormat("%s %s %d (%d points, on %d): %s; nearest detection %.2f m",
                                        source, handle ? "handle" : "knob", f->instance,
                                        count(f->instance), f->parent, why, nearest));
  }
}

// Why a door's hinge is wrong: the face rectangle against the door's own
// points (in the rectangle's u / v), and the handles found on the face.
std::string WrongHingeWhy(const cloud::Points& points, const std::vector<int32_t>& instance,
                          const SemanticMap& map, int32_t door, int region,
                          const DetectedHinge& hinge, float axis_error) {
  const MapRegion& m = map.regions[region];
  const RegionGeometry& g = m.geometry;
  float u0 = 1e9f, u1 = -1e9f, v0 = 1e9f, v1 = -1e9f;
  for (size_t i = 0; i < instance.size(); ++i) {
    if (instance[i] != door) continue;
    const Eigen::Vector3f p = points[i];
    u0 = std::min(u0, g.u.dot(p)), u1 = std::max(u1, g.u.dot(p));
    v0 = std::min(v0, g.v.dot(p)), v1 = std::max(v1, g.v.dot(p));
  }
  std::string handles;
  for (int f : m.fixtures) {
    const DetectedFixture& x = map.fixtures[f];
    if (x.kind != DetectedFixture::Kind::kHandle) continue;
    absl::StrAppend(&handles, absl::StrFormat(" [u %.3f v %.3f len %.2f %s]", g.u.dot(x.position),
                                              g.v.dot(x.position), x.size,
                                              std::abs(x.axis.dot(g.v)) > 0.7f ? "vert" : "horz"));
  }
  return absl::StrFormat(
      "got %s at u %.3f v %.3f, axis off %.1f cm; region %d '%s' (%zu points) extents u "
      "%.3f..%.3f v %.3f..%.3f, "
      "door's points u %.3f..%.3f v %.3f..%.3f; handles%s",
      hinge.side, g.u.dot(hinge.point), g.v.dot(hinge.point), 100 * axis_error, region, m.label,
      m.region.points.size(), g.u_min, g.u_max, g.v_min, g.v_max, u0, u1, v0, v1,
      handles.empty() ? " none" : handles);
}

void ScoreHinges(const KitchenScan& scan, const std::string& source,
                 const cloud::Points& data_points, const std::vector<int32_t>& instance,
                 const std::map<int32_t, int>& points_of, const SemanticMap& map,
                 KitchenScores* s) {
  for (const auto& h : scan.scene.hinges) {
    const auto it = points_of.find(h.door);
    if (it == points_of.end() || it->second < kVisibleDoorPoints) continue;
    ++s->doors_truth;
    const int region = RegionOfInstance(instance, map, h.door);
    if (region < 0 || map.regions[region].hinge < 0) {
      std::string why = FrontFate(instance, map, h.door, region);
      if (region >= 0) {
        int handles = 0;
        for (int f : map.regions[region].fixtures)
          handles += map.fixtures[f].kind == DetectedFixture::Kind::kHandle;
        absl::StrAppend(&why, ", ", handles, " handles found on it");
      }
      s->misses.push_back(
          absl::StrFormat("%s door %d (hinge %s): %s", source, h.door, h.side, why));
      continue;
    }
    const MapRegion* best = &map.regions[region];
    const DetectedHinge& d = map.hinges[best->hinge];
    ++s->doors_scored;
    s->side_right += d.side == h.side;
    // Distance of the true axis point to the detected axis line.
    const Eigen::Vector3f off = h.point.cast<float>() - d.point;
    const float dist = (off - d.axis * d.axis.dot(off)).norm();
    const bool parallel = std::abs(d.axis.dot(h.axis.cast<float>())) > kAxisParallelCos;
    s->axis_error_sum += dist;
    s->axis_within += parallel && dist <= kAxisWithin;
    if (d.side != h.side || !parallel || dist > kAxisWithin)
      s->misses.push_back(
          absl::StrFormat("%s door %d (hinge %s): %s", source, h.door, h.side,
                          WrongHingeWhy(data_points, instance, map, h.door, region, d, dist)));
  }
}

std::string Fixed(double v) { return absl::StrFormat("%.2f", v); }

std::string TableText(const std::string& title, const eval::ConfusionMatrix& m) {
  std::ostringstream out;
  out << absl::StrFormat("%s (%d items)\n", title, m.total());
  out << absl::StrFormat("  %-12s %6s %6s %6s %8s\n", "label", "prec.", "rec.", "F1", "items");
  double p = 0, r = 0, f = 0;
  int n = 0;
  for (int k = 0; k < m.num_classes(); ++k) {
    const auto sc = m.Scores(k);
    out << absl::StrFormat("  %-12s %6s %6s %6s %8d\n", m.class_names()[k], Fixed(sc.precision),
                           Fixed(sc.recall), Fixed(sc.f1), sc.support);
    if (sc.support == 0) continue;
    p += sc.precision;
    r += sc.recall;
    f += sc.f1;
    ++n;
  }
  out << absl::StrFormat("  %-12s %6s %6s %6s\n", "macro", Fixed(n ? p / n : 0),
                         Fixed(n ? r / n : 0), Fixed(n ? f / n : 0));
  out << absl::StrFormat("  item accuracy %s\n", Fixed(m.OverallAccuracy()));
  return out.str();
}

}  // namespace

double KitchenScores::FixturePrecision() const {
  return Share(handles_correct + knobs_correct, handles_found + knobs_found);
}
double KitchenScores::FixtureRecall() const {
  return Share(handles_recalled + knobs_recalled, handles_truth + knobs_truth);
}
double KitchenScores::HingeSideRight() const { return Share(side_right, doors_truth); }
double KitchenScores::HingeAxisWithin() const { return Share(axis_within, doors_truth); }

int RegionOfInstance(const std::vector<int32_t>& instance, const SemanticMap& map, int32_t object) {
  int best = -1;
  size_t best_count = 0;
  for (size_t r = 0; r < map.regions.size(); ++r) {
    const auto& points = map.regions[r].region.points;
    size_t count = 0;
    for (uint32_t i : points) count += i < instance.size() && instance[i] == object;
    if (count > best_count && count * 2 > points.size()) {
      best_count = count;
      best = static_cast<int>(r);
    }
  }
  return best;
}

absl::Status ScoreMap(const KitchenScan& scan, const TrainingScan& data, const SemanticMap& map,
                      KitchenScores* scores) {
  const std::string& source = data.source;
  auto instance = cloud::ReadIntField(scan.cloud, "instance");
  if (!instance.ok()) return instance.status();
  if (instance->size() != data.points.size() || data.classes.size() != data.points.size())
    return absl::InvalidArgumentError(absl::StrCat("kitchen score: ", instance->size(),
                                                   " instances and ", data.classes.size(),
                                                   " classes for ", data.points.size(), " points"));
  for (const MapRegion& m : map.regions) {
    for (uint32_t i : m.region.points) {
      if (i >= data.points.size())
        return absl::InvalidArgumentError("kitchen score: the map is not of this scan");
    }
  }
  std::map<int32_t, int> points_of;
  for (int32_t id : *instance) ++points_of[id];
  ScoreItems(data, map, scores);
  ScoreFixtures(scan, source, *instance, points_of, map, scores);
  ScoreHinges(scan, source, data.points, *instance, points_of, map, scores);
  for (const auto& w : map.warnings) scores->warnings.push_back(w);
  return absl::OkStatus();
}

nlohmann::json TableJson(const eval::ConfusionMatrix& m) {
  nlohmann::json j = m.ToJson();
  double p = 0, r = 0, f = 0;
  int n = 0;
  for (int k = 0; k < m.num_classes(); ++k) {
    const auto s = m.Scores(k);
    if (s.support == 0) continue;
    p += s.precision;
    r += s.recall;
    f += s.f1;
    ++n;
  }
  j["macro_precision"] = n ? p / n : 0;
  j["macro_recall"] = n ? r / n : 0;
  j["macro_f1_mean"] = n ? f / n : 0;
  j["item_accuracy"] = m.OverallAccuracy();
  j["items"] = m.total();
  return j;
}

nlohmann::json ScoresJson(const KitchenScores& s) {
  nlohmann::json j;
  j["horizontal"] = TableJson(s.horizontal);
  j["vertical"] = TableJson(s.vertical);
  j["furniture"] = TableJson(s.furniture);
  j["fixtures"] = {{"precision", s.FixturePrecision()},
                   {"recall", s.FixtureRecall()},
                   {"found", s.handles_found + s.knobs_found},
                   {"truth", s.handles_truth + s.knobs_truth},
                   {"handle_precision", Share(s.handles_correct, s.handles_found)},
                   {"handle_recall", Share(s.handles_recalled, s.handles_truth)},
                   {"knob_precision", Share(s.knobs_correct, s.knobs_found)},
                   {"knob_recall", Share(s.knobs_recalled, s.knobs_truth)}};
  j["hinges"] = {{"doors", s.doors_truth},
                 {"scored", s.doors_scored},
                 {"side_right", s.HingeSideRight()},
                 {"axis_within_3cm", s.HingeAxisWithin()},
                 {"side_right_of_scored", Share(s.side_right, s.doors_scored)},
                 {"axis_within_3cm_of_scored", Share(s.axis_within, s.doors_scored)},
                 {"mean_axis_error_m", s.doors_scored ? s.axis_error_sum / s.doors_scored : 0.0}};
  j["warnings"] = s.warnings;
  j["scans"] = s.scans;
  j["mean_map_seconds"] = s.scans ? s.map_seconds / s.scans : 0.0;
  return j;
}

std::string ScoresText(const KitchenScores& s) {
  std::ostringstream out;
  out << "Table IV: performance of the CRF models (items = grown regions, " << s.scans
      << " test scans)\n";
  out << TableText("Horizontal planes", s.horizontal) << "\n";
  out << TableText("Vertical planes", s.vertical) << "\n";
  out << TableText("Furniture candidates", s.furniture) << "\n";
  out << absl::StrFormat(
      "Fixtures: precision %s recall %s (handles %s / %s of %d, knobs %s / %s of %d)\n",
      Fixed(s.FixturePrecision()), Fixed(s.FixtureRecall()),
      Fixed(Share(s.handles_correct, s.handles_found)),
      Fixed(Share(s.handles_recalled, s.handles_truth)), s.handles_truth,
      Fixed(Share(s.knobs_correct, s.knobs_found)), Fixed(Share(s.knobs_recalled, s.knobs_truth)),
      s.knobs_truth);
  out << absl::StrFormat(
      "Hinges: %d visible doors, %d with a hinge; side right %s, axis within 3 cm %s of the "
      "doors (%s / %s of those with a hinge, mean axis error %.1f cm)\n",
      s.doors_truth, s.doors_scored, Fixed(s.HingeSideRight()), Fixed(s.HingeAxisWithin()),
      Fixed(Share(s.side_right, s.doors_scored)), Fixed(Share(s.axis_within, s.doors_scored)),
      s.doors_scored ? 100 * s.axis_error_sum / s.doors_scored : 0.0);
  out << absl::StrFormat("Mean map time %.2f s per scan\n",
                         s.scans ? s.map_seconds / s.scans : 0.0);
  return out.str();
}

absl::Status SimulatedEvalOptions::Validate() const {
  if (train < 1) return absl::InvalidArgumentError("kitchen eval: train must be >= 1");
  if (test < 1) return absl::InvalidArgumentError("kitchen eval: test must be >= 1");
  if (first_train_seed + train > first_test_seed && first_test_seed + test > first_train_seed)
    return absl::InvalidArgumentError("kitchen eval: training and test seeds overlap");
  if (!(fine_step_deg >= 0.05 && fine_step_deg <= 2) ||
      !(wide_step_deg >= 0.05 && wide_step_deg <= 2))
    return absl::InvalidArgumentError("kitchen eval: scan steps must be in [0.05, 2] degrees");
  if (kitchen.units < 2 || kitchen.units > 10)
    return absl::InvalidArgumentError("kitchen eval: units must be in [2, 10]");
  return map.Validate();
}

absl::StatusOr<KitchenModel> TrainOnSimulatedKitchens(const SimulatedEvalOptions& options,
                                                      const EvalProgress& progress) {
  if (auto s = options.Validate(); !s.ok()) return s;
  std::vector<TrainingScan> training;
  for (int k = 0; k < options.train; ++k) {
    const uint64_t seed = options.first_train_seed + k;
    if (progress) progress(absl::StrCat("simulating training kitchen ", seed));
    auto scan =
        SimulateKitchen(seed, options.fine_step_deg, options.wide_step_deg, options.kitchen);
    if (!scan.ok()) return scan.status();
    auto data = ToTrainingScan(*scan, absl::StrCat("seed ", seed));
    if (!data.ok()) return data.status();
    training.push_back(*std::move(data));
  }
  if (progress) progress("training");
  return TrainModel(training, options.map);
}

absl::StatusOr<KitchenScores> EvaluateOnSimulatedKitchens(const KitchenModel& model,
                                                          const SimulatedEvalOptions& options,
                                                          const MapObserver& observer,
                                                          const EvalProgress& progress) {
  if (auto s = options.Validate(); !s.ok()) return s;
  KitchenScores scores;
  for (int k = 0; k < options.test; ++k) {
    const uint64_t seed = options.first_test_seed + k;
    if (progress) progress(absl::StrCat("mapping test kitchen ", seed));
    auto scan =
        SimulateKitchen(seed, options.fine_step_deg, options.wide_step_deg, options.kitchen);
    if (!scan.ok()) return scan.status();
    auto data = ToTrainingScan(*scan, absl::StrCat("seed ", seed));
    if (!data.ok()) return data.status();
    const auto t = Clock::now();
    auto map = BuildMap(model, data->points);
    if (!map.ok()) return map.status();
    scores.map_seconds += Since(t);
    ++scores.scans;
    if (observer) observer(k, *scan, *data, *map);
    if (auto s = ScoreMap(*scan, *data, *map, &scores); !s.ok()) return s;
  }
  return scores;
}

}  // namespace percept::kitchen
