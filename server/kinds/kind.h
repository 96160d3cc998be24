// What the server knows about each model kind: how to train it, how to turn
// a stored v1::Model into the runtime form requests use, and what that form
// can serve. A kind's code lives in core/<kind>/; this is the thin adapter
// the server calls, so adding a kind means one file here plus one line in
// the registry (kind.cc). Kinds without an adapter answer UNIMPLEMENTED
// "model kind AMN is not implemented yet".
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/label_map.h"
#include "core/cloud/point_cloud.h"
#include "percept/v1/model.pb.h"
#include "percept/v1/perception.pb.h"

namespace percept::tabletop {
class Categorizer;
}  // namespace percept::tabletop
namespace percept::localize {
struct LocalizerModel;
}  // namespace percept::localize

namespace percept::server::kinds {

using Parameters = std::map<std::string, std::string>;

// Per-point output of a labeling kind, in cloud order.
struct Labeling {
  std::vector<int32_t> labels;    // Class index into the model's class_names; -1: unlabeled.
  std::vector<float> confidence;  // In [0, 1].
  // Per point: the segment (superpixel, plane, object group) it belongs to,
  // -1 none; empty for kinds without segments (LabelResponse.segments).
  std::vector<int32_t> segments;
  // The semantic map of a KITCHEN_CRF model (LabelResponse.semantic_map); null otherwise.
  std::shared_ptr<const v1::SemanticMap> semantic_map;
};

// The parsed, immutable form of one stored model version, built once when
// the version loads and shared by every request.
class Runtime {
 public:
  virtual ~Runtime() = default;
  virtual bool CanLabel() const { return false; }
  // Only called when CanLabel(). Stops with CANCELLED when `cancel` fires.
  virtual absl::StatusOr<Labeling> Label(const cloud::PointCloud& cloud,
                                         const CancelToken& cancel) const;
  // The tabletop categorizer of a BLN model (Categorize RPC); nullptr otherwise.
  virtual const tabletop::Categorizer* categorizer() const { return nullptr; }
  // The model database of a CASCADE model (Localize RPC); nullptr otherwise.
  virtual const localize::LocalizerModel* localizer() const { return nullptr; }
};

// Label(model, cloud, cancel) of the core model's own namespace (found by
// argument-dependent lookup): amn::Label, pointwise::Label.
template <typename Model>
auto CoreLabel(const Model& model, const cloud::PointCloud& cloud, const CancelToken& cancel) {
  return Label(model, cloud, cancel);
}

// The Runtime of a kind whose core model labels points through CoreLabel.
template <typename Model>
class LabelingRuntime final : public Runtime {
 public:
  explicit LabelingRuntime(Model model) : model_(std::move(model)) {}

  bool CanLabel() const override { return true; }

  absl::StatusOr<Labeling> Label(const cloud::PointCloud& cloud,
                                 const CancelToken& cancel) const override {
    auto result = CoreLabel(model_, cloud, cancel);
    if (!result.ok()) return result.status();
    return Labeling{std::move(result->labels), std::move(result->confidence), {}, nullptr};
  }

 private:
  const Model model_;
};

class Kind {
 public:
  virtual ~Kind() = default;
  virtual v1::ModelKind kind() const = 0;
  // Checks TrainRequest.parameters; the message names the bad key.
  virtual absl::Status ValidateParameters(const Parameters& parameters) const = 0;
  // Learns from labeled clouds (labels index `class_names`, -1 ignored) and
  // returns a Model with its params, info.hyper_parameters and any
  // kind-specific info.training_stats set (the job adds "seconds").
  virtual absl::StatusOr<v1::Model> Train(const std::vector<cloud::LabeledCloud>& data,
                                          const std::vector<std::string>& class_names,
                                          const Parameters& parameters,
                                          const JobContext& job) const = 0;
  // Builds the runtime form; INVALID_ARGUMENT when the parameters are
  // missing or inconsistent.
  virtual absl::StatusOr<std::shared_ptr<const Runtime>> Load(const v1::Model& model) const = 0;
  // A kind that simulates its own training data when `parameters` ask for
  // it (CASCADE with sim_scans > 0): the label map of that data, so a
  // request may come without clouds or files; nullopt otherwise.
  virtual std::optional<cloud::LabelMap> SimulatedLabelMap(const Parameters&) const {
    return std::nullopt;
  }
};

// A Model of `kind` whose info has the kind, the hyper-parameters and the
// class names set: what every kind's Train starts from.
v1::Model NewModel(v1::ModelKind kind, const Parameters& hyper_parameters,
                   const std::vector<std::string>& class_names);

// "POINTWISE", "AMN", ...; "KIND_<n>" for a value outside the enum.
std::string KindName(v1::ModelKind kind);

// The adapter of `kind`. INVALID_ARGUMENT for MODEL_KIND_UNSPECIFIED or a
// value outside the enum (naming `field`), UNIMPLEMENTED for a kind without
// an adapter yet.
absl::StatusOr<const Kind*> FindKind(v1::ModelKind kind, absl::string_view field = "kind");

// FindKind(model.info().kind()) then Load, with exceptions caught.
absl::StatusOr<std::shared_ptr<const Runtime>> LoadRuntime(const v1::Model& model);

// The adapter of POINTWISE (pointwise_kind.cc).
const Kind& PointwiseKind();
// The adapter of AMN (amn_kind.cc).
const Kind& AmnKind();
// The adapter of BLN (bln_kind.cc).
const Kind& BlnKind();
// The adapters of RGBD_MRF and GEOMETRIC (rgbd_kind.cc).
const Kind& RgbdMrfKind();
const Kind& GeometricKind();
// The adapter of KITCHEN_CRF (kitchen_kind.cc).
const Kind& KitchenKind();
// The adapter of CASCADE (cascade_kind.cc).
const Kind& CascadeKind();

}  // namespace percept::server::kinds
