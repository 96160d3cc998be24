// The tabletop categorizer (bln paper, sections V-VIII): segmentation,
// features, EM discretization and a Bayesian logic network, trained from
// labeled views and applied to new ones. For every object candidate it
// returns P(objectT(O) | evidence) (equation 2), the most probable category
// and that probability as its confidence.
//
// Training views carry per point a category (class index, -1 none) and an
// instance id (< 0 none). A candidate takes the category of the instance it
// matches with IoU >= min_iou; one matching no instance is `ambiguous` (as
// the paper trains its ambiguous class) when ambiguous_class is non-empty,
// and is skipped otherwise.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/bln/discretizer.h"
#include "core/bln/network.h"
#include "core/tabletop/features.h"
#include "core/tabletop/segmentation.h"
#include "percept/v1/model.pb.h"

namespace percept::tabletop {

struct CategorizerOptions {
  SegmentationOptions segmentation;
  FeatureOptions features;
  bln::DiscretizerOptions discretizer;
  double laplace = 1;                         // Pseudo-count per CPT cell.
  double min_iou = 0.5;                       // Candidate-to-instance match in training.
  std::string ambiguous_class = "ambiguous";  // Empty: no ambiguous class.
  std::vector<std::string> without;  // Fragment groups left out (3d, relations, 2d, thermal).

  // Keys: laplace, min_iou, ambiguous_class, without (comma-separated),
  // up (x,y,z), plane_distance, near_height, cluster_tolerance,
  // min_cluster_points, min_component_points, use_amplitude,
  // range_compensated_amplitude, flying_pixel_jump, low_confidence_share,
  // low_confidence_depth, amplitude_components, low_confidence_ray_height,
  // component_smooth_deg, max_clusters, folds.
  static absl::StatusOr<CategorizerOptions> FromParameters(
      const std::map<std::string, std::string>& parameters);
  std::map<std::string, std::string> ToParameters() const;
  // These segmentation options with per-request overrides (the Categorize
  // RPC's options: a robot's own `up`, plane_distance, ...). Only the
  // segmentation keys may change; the rest were fixed by training.
  // INVALID_ARGUMENT naming the key or the bad value.
  absl::StatusOr<SegmentationOptions> SegmentationFor(
      const std::map<std::string, std::string>& overrides) const;
  absl::Status Validate() const;
};

struct TrainingView {
  const cloud::PointCloud* cloud = nullptr;
  SceneImages images;
  std::vector<int32_t> category;  // Per point.
  std::vector<int32_t> instance;  // Per point.
  std::string source;
};

struct CategorizedObject {
  const ObjectCandidate* candidate = nullptr;  // In SceneResult::segmentation.
  ObjectFeatures features;
  std::map<std::string, std::string> evidence;  // Ground variable -> value.
  std::vector<double> posterior;                // Over classes().
  int category = -1;
  double confidence = 0;
};

struct SceneResult {
  Segmentation segmentation;
  std::vector<CategorizedObject> objects;
  std::map<std::string, double> seconds;  // segmentation, features, inference.
};

// The features of every candidate of a view, with its truth.
struct LabeledObject {
  ObjectFeatures features;
  int category = -1;  // Index into the categorizer's classes.
};

class Categorizer {
 public:
  // `classes`: the category names the views' category indices refer to
  // (ambiguous_class is appended when not among them). `declarations`: the
  // model file text (DefaultDeclarations() for the paper's structure).
  static absl::StatusOr<Categorizer> Train(const std::vector<TrainingView>& views,
                                           std::vector<std::string> classes,
                                           const std::string& declarations,
                                           const CategorizerOptions& options,
                                           const JobContext& job = {});
  // The same from already extracted objects (e.g. to train ablations on one
  // feature extraction).
  static absl::StatusOr<Categorizer> TrainOnObjects(
      const std::vector<std::vector<LabeledObject>>& views, std::vector<std::string> classes,
      const std::string& declarations, const CategorizerOptions& options,
      const CancelToken& cancel = {});

  absl::StatusOr<SceneResult> Categorize(const cloud::PointCloud& cloud, const SceneImages& images,
                                         const CancelToken& cancel = {}) const;
  // The same with other segmentation options (CategorizerOptions::SegmentationFor).
  absl::StatusOr<SceneResult> Categorize(const cloud::PointCloud& cloud, const SceneImages& images,
                                         const SegmentationOptions& segmentation,
                                         const CancelToken& cancel = {}) const;
  // Posterior of the candidates of one view from their features.
  absl::StatusOr<std::vector<CategorizedObject>> Infer(const std::vector<ObjectFeatures>& features,
                                                       const CancelToken& cancel = {}) const;

  const std::vector<std::string>& classes() const { return classes_; }
  const CategorizerOptions& options() const { return options_; }
  const bln::Network& network() const { return *network_; }

  void ToProto(v1::BlnParams* params) const;
  static absl::StatusOr<Categorizer> FromProto(const v1::BlnParams& params);

 private:
  bln::World MakeWorld(const std::vector<ObjectFeatures>& objects) const;

  std::vector<std::string> classes_;
  CategorizerOptions options_;
  std::string declarations_;
  std::map<std::string, bln::Discretizer> discretizers_;  // Learned function -> EM bins.
  std::shared_ptr<const bln::Network> network_;
  uint32_t training_objects_ = 0, training_scenes_ = 0;
};

// The text of data/bln/tabletop.bln, compiled in.
const std::string& DefaultDeclarations();

// Features and truth of every candidate of a training view (segmentation
// and feature options from `options`).
absl::StatusOr<std::vector<LabeledObject>> ExtractLabeledObjects(const TrainingView& view,
                                                                 int ambiguous,
                                                                 const CategorizerOptions& options,
                                                                 const CancelToken& cancel = {});

}  // namespace percept::tabletop
