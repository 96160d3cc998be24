#include "core/tabletop/scoring.h"

#include <cstdio>
#include <unordered_map>

#include "core/sim/sensor.h"

namespace percept::tabletop {
namespace {

std::unordered_map<int32_t, int64_t> InstanceSizes(const std::vector<int32_t>& instance) {
  std::unordered_map<int32_t, int64_t> sizes;
  for (int32_t id : instance) {
    if (id >= 0) ++sizes[id];
  }
  return sizes;
}

int32_t Match(const std::vector<uint32_t>& candidate, const std::vector<int32_t>& instance,
              const std::unordered_map<int32_t, int64_t>& sizes, double min_iou) {
  std::unordered_map<int32_t, int64_t> overlap;
  int64_t scored = 0;
  for (uint32_t i : candidate) {
    if (i >= instance.size() || instance[i] == kUnscored) continue;
    ++scored;
    if (instance[i] >= 0) ++overlap[instance[i]];
  }
  for (const auto& [id, shared] : overlap) {
    const double uni = static_cast<double>(scored + sizes.at(id) - shared);
    if (static_cast<double>(shared) / uni >= min_iou) return id;
  }
  return -1;
}

bool OffSurface(int32_t artifact) {
  using sim::Artifact;
  return artifact == static_cast<int32_t>(Artifact::kMixedPixel) ||
         artifact == static_cast<int32_t>(Artifact::kGlassDisplaced) ||
         artifact == static_cast<int32_t>(Artifact::kSpecularStray);
}

}  // namespace

absl::StatusOr<std::vector<int32_t>> ScoringInstances(const cloud::PointCloud& cloud) {
  if (!cloud.HasField("instance")) {
    return absl::InvalidArgumentError("a scored cloud needs an 'instance' field");
  }
  auto instance = cloud::ReadIntField(cloud, "instance");
  if (!instance.ok()) return instance.status();
  for (auto& id : *instance) {
    if (id <= 0) id = -1;
  }
  if (!cloud.HasField("artifact")) return instance;
  auto artifact = cloud::ReadIntField(cloud, "artifact");
  if (!artifact.ok()) return artifact.status();
  for (size_t i = 0; i < instance->size(); ++i) {
    if (OffSurface((*artifact)[i])) (*instance)[i] = kUnscored;
  }
  return instance;
}

int32_t MatchInstance(const std::vector<uint32_t>& candidate, const std::vector<int32_t>& instance,
                      double min_iou) {
  return Match(candidate, instance, InstanceSizes(instance), min_iou);
}

SegmentationScore ScoreSegmentation(const std::vector<ObjectCandidate>& objects,
                                    const std::vector<int32_t>& instance, double min_iou,
                                    int min_object_points) {
  const auto sizes = InstanceSizes(instance);
  SegmentationScore score;
  score.candidates = static_cast<int>(objects.size());
  for (const auto& [id, size] : sizes) {
    if (size >= min_object_points) ++score.objects;
  }
  for (const auto& object : objects) {
    const int32_t id = Match(object.indices, instance, sizes, min_iou);
    if (id >= 0 && sizes.at(id) >= min_object_points) ++score.matched;
  }
  return score;
}

namespace {

struct Counts {
  int64_t correct = 0, number = 0;
  double ratio() const { return number ? static_cast<double>(correct) / number : 0; }
};

Counts ObjectCounts(const eval::ConfusionMatrix& m, const std::string& ambiguous) {
  Counts c;
  for (int k = 0; k < m.num_classes(); ++k) {
    if (m.class_names()[k] == ambiguous) continue;
    c.correct += m.count(k, k);
    c.number += m.Scores(k).support;
  }
  return c;
}

}  // namespace

double ObjectsAccuracy(const eval::ConfusionMatrix& m, const std::string& ambiguous) {
  return ObjectCounts(m, ambiguous).ratio();
}

std::string PaperTable(const eval::ConfusionMatrix& m, const std::string& ambiguous) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-22s %8s %8s %7s\n", "Class", "Correct", "Number", "Ratio");
  out += line;
  Counts all;
  for (int k = 0; k < m.num_classes(); ++k) {
    const int64_t number = m.Scores(k).support;
    all.correct += m.count(k, k);
    all.number += number;
    const std::string name = std::to_string(k + 1) + " - " + m.class_names()[k];
    std::snprintf(line, sizeof line, "%-22s %8lld %8lld %7.2f\n", name.c_str(),
                  static_cast<long long>(m.count(k, k)), static_cast<long long>(number),
                  number ? static_cast<double>(m.count(k, k)) / number : 0.0);
    out += line;
  }
  const Counts objects = ObjectCounts(m, ambiguous);
  const std::string n = std::to_string(m.num_classes());
  std::snprintf(line, sizeof line, "%-22s %8lld %8lld %7.2f\n", ("overall (1-" + n + ")").c_str(),
                static_cast<long long>(all.correct), static_cast<long long>(all.number),
                all.ratio());
  out += line;
  std::snprintf(line, sizeof line, "%-22s %8lld %8lld %7.2f\n\n", "objects (non-ambiguous)",
                static_cast<long long>(objects.correct), static_cast<long long>(objects.number),
                objects.ratio());
  out += line;
  std::snprintf(line, sizeof line, "%-14s", "truth \\ cat.");
  out += line;
  for (const auto& name : m.class_names()) {
    std::snprintf(line, sizeof line, " %10.10s", name.c_str());
    out += line;
  }
  out += "\n";
  for (int t = 0; t < m.num_classes(); ++t) {
    std::snprintf(line, sizeof line, "%-14.14s", m.class_names()[t].c_str());
    out += line;
    for (int p = 0; p < m.num_classes(); ++p) {
      std::snprintf(line, sizeof line, " %10lld", static_cast<long long>(m.count(t, p)));
      out += line;
    }
    out += "\n";
  }
  return out;
}

nlohmann::json PaperJson(const eval::ConfusionMatrix& m, const std::string& ambiguous) {
  nlohmann::json j = m.ToJson();
  const Counts objects = ObjectCounts(m, ambiguous);
  j["objects_accuracy"] = objects.ratio();
  j["objects"] = {{"correct", objects.correct}, {"number", objects.number}};
  return j;
}

}  // namespace percept::tabletop
