// Stored forms of the rgbd models (proto/percept/v1/model.proto:
// RgbdMrfParams, GeometricParams). FromProto checks the version, every
// size, class index and value (ValidateModel), so a corrupt model file is
// an INVALID_ARGUMENT, never a crash.
#pragma once

#include "absl/status/statusor.h"
#include "core/rgbd/geometric.h"
#include "core/rgbd/mrf.h"
#include "percept/v1/model.pb.h"

namespace percept::rgbd {

constexpr uint32_t kMrfProtoVersion = 1;

void MrfToProto(const MrfModel& model, v1::RgbdMrfParams* message);
absl::StatusOr<MrfModel> MrfFromProto(const v1::RgbdMrfParams& message);

void GeometricToProto(const GeometricOptions& options, v1::GeometricParams* message);
absl::StatusOr<GeometricOptions> GeometricFromProto(const v1::GeometricParams& message);

}  // namespace percept::rgbd
