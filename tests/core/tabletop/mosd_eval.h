// The two mOSD measurements of issue 6, shared by the tests and
// percept_tabletop_eval: segmentation precision / recall against the
// instance labels, and boxes (learn0-8) against cylinders (learn33-40) with
// a BLN trained on half of each kind's files and tested on the others
// (the default model file, or the given declarations).
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "core/tabletop/categorizer.h"
#include "core/tabletop/scoring.h"
#include "tests/core/tabletop/mosd_data.h"

namespace percept::tabletop::testing {

struct MosdSegmentationResult {
  SegmentationScore objects, parts;                      // Against MosdObjects / MosdParts.
  std::vector<std::pair<int, SegmentationScore>> files;  // Per file, objects.
  double seconds_per_scene = 0;
};

inline absl::StatusOr<MosdSegmentationResult> MosdSegmentation() {
  MosdSegmentationResult r;
  double seconds = 0;
  for (int n : MosdAll()) {
    auto cloud = cloud::ReadCloud(MosdPath(n));
    if (!cloud.ok()) return cloud.status();
    const auto start = std::chrono::steady_clock::now();
    auto seg = Segment(*cloud, SegmentationOptions{});
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!seg.ok()) return seg.status();
    const auto s = ScoreSegmentation(seg->objects, MosdObjects(*cloud));
    r.objects.Add(s);
    r.parts.Add(ScoreSegmentation(seg->objects, MosdParts(*cloud)));
    r.files.emplace_back(n, s);
  }
  r.seconds_per_scene = seconds / MosdAll().size();
  return r;
}

struct MosdCategorizationResult {
  int correct = 0, scored = 0;
  double accuracy() const { return scored ? static_cast<double>(correct) / scored : 0; }
  double train_seconds = 0, test_seconds_per_scene = 0;
};

inline absl::StatusOr<MosdCategorizationResult> MosdBoxesVsCylinders(
    const std::string& declarations = DefaultDeclarations()) {
  struct View {
    cloud::PointCloud cloud;
    int category;
  };
  auto load = [](const std::vector<int>& files, int category,
                 std::vector<View>* out) -> absl::Status {
    for (int n : files) {
      auto cloud = cloud::ReadCloud(MosdPath(n));
      if (!cloud.ok()) return cloud.status();
      out->push_back({*std::move(cloud), category});
    }
    return absl::OkStatus();
  };
  std::vector<View> train, test;
  for (const auto& s : {load({0, 2, 4, 6, 8}, 0, &train), load({33, 35, 37, 39}, 1, &train),
                        load({1, 3, 5, 7}, 0, &test), load({34, 36, 38, 40}, 1, &test)}) {
    if (!s.ok()) return s;
  }
  std::vector<TrainingView> views;
  for (const auto& v : train) {
    TrainingView t{&v.cloud,
                   {},
                   std::vector<int32_t>(v.cloud.size(), v.category),
                   MosdObjects(v.cloud),
                   "mosd"};
    views.push_back(std::move(t));
  }
  MosdCategorizationResult r;
  auto start = std::chrono::steady_clock::now();
  auto categorizer = Categorizer::Train(views, {"box", "cylinder"}, declarations, {});
  if (!categorizer.ok()) return categorizer.status();
  r.train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  start = std::chrono::steady_clock::now();
  for (const auto& v : test) {
    auto result = categorizer->Categorize(v.cloud, {});
    if (!result.ok()) return result.status();
    const auto instance = MosdObjects(v.cloud);
    for (const auto& o : result->objects) {
      if (MatchInstance(o.candidate->indices, instance) < 0) continue;
      ++r.scored;
      r.correct += o.category == v.category;
    }
  }
  r.test_seconds_per_scene =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / test.size();
  return r;
}

}  // namespace percept::tabletop::testing
