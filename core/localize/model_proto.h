// The stored form of the localizer's model database (proto/percept/v1/
// model.proto: CascadeParams): per class its cascades as OpenCV cascade
// XML, its point model and samples; the detection and matching options as
// KEY=VALUE text (params.h). FromProto checks the version, every cascade
// (a malformed one is INVALID_ARGUMENT naming the class and modality) and
// every size, so a corrupt model never crashes a request.
#pragma once

#include <vector>

#include "absl/status/statusor.h"
#include "core/localize/localizer.h"
#include "percept/v1/model.pb.h"

namespace percept::localize {

constexpr uint32_t kCascadeProtoVersion = 1;

struct LocalizerModel {
  std::vector<ClassModel> classes;
  LocalizeOptions options;
  int training_scans = 0;
};

absl::Status ToProto(const LocalizerModel& model, v1::CascadeParams* message);
absl::StatusOr<LocalizerModel> FromProto(const v1::CascadeParams& message);

}  // namespace percept::localize
