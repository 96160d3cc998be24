// Scoring tabletop segmentations against per-point instance labels (the
// issue's acceptance on mOSD): a ground-truth object counts as found when a
// candidate overlaps it with IoU >= min_iou; precision = matched candidates /
// candidates, recall = matched objects / objects. Also the truth of a
// candidate for training and scoring the categorizer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

#include "core/eval/confusion.h"
#include "core/tabletop/segmentation.h"

namespace percept::tabletop {

struct SegmentationScore {
  int candidates = 0, objects = 0, matched = 0;
  double precision() const { return candidates ? static_cast<double>(matched) / candidates : 1; }
  double recall() const { return objects ? static_cast<double>(matched) / objects : 1; }
  void Add(const SegmentationScore& o) {
    candidates += o.candidates;
    objects += o.objects;
    matched += o.matched;
  }
};

// Per-point instance id of a point whose truth is unknown: it is left out of
// both sides of every IoU (neither object nor background), like the `void`
// label of image segmentation benchmarks.
constexpr int32_t kUnscored = -2;

// The per-point instance ids to score against, from a cloud's `instance`
// field: ids <= 0 become -1 (background). When the cloud also has core/sim's
// `artifact` field, points the sensor placed off the surface they belong to
// (mixed/flying pixels, glass returns displaced below the support, specular
// strays) become kUnscored: their position is not the object's, so no
// segmentation can or should put them with it. INVALID_ARGUMENT without an
// `instance` field.
absl::StatusOr<std::vector<int32_t>> ScoringInstances(const cloud::PointCloud& cloud);

// The ground-truth instance a candidate matches (IoU >= min_iou), or -1.
// `instance` has one id per cloud point; ids < 0 are background (table,
// invalid), kUnscored points count on neither side. A candidate matches at
// most one instance (IoU >= 0.5 makes that unique).
int32_t MatchInstance(const std::vector<uint32_t>& candidate, const std::vector<int32_t>& instance,
                      double min_iou = 0.5);

// Ground-truth objects are the distinct ids >= 0 with at least
// min_object_points points.
SegmentationScore ScoreSegmentation(const std::vector<ObjectCandidate>& objects,
                                    const std::vector<int32_t>& instance, double min_iou = 0.5,
                                    int min_object_points = 1);

// Categorization scores in the layout of the paper's Tables I and II: per
// class correct / number / ratio (rows = ground truth), "overall" over all
// classes and "objects" over the classes other than `ambiguous` (the
// paper's classes 1-6), then the confusion matrix.
double ObjectsAccuracy(const eval::ConfusionMatrix& confusion, const std::string& ambiguous);
std::string PaperTable(const eval::ConfusionMatrix& confusion, const std::string& ambiguous);
// confusion.ToJson() plus objects_accuracy and objects (correct, number).
nlohmann::json PaperJson(const eval::ConfusionMatrix& confusion, const std::string& ambiguous);

}  // namespace percept::tabletop
