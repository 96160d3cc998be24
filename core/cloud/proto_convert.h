// Conversions between core clouds and the wire messages of
// proto/percept/v1/cloud.proto and model.proto. FromProto validates the
// message (see PointCloud::Validate; also rejects is_bigendian) and names the
// offending field, e.g. "cloud.point_step: 12 is smaller than field 'z'
// (offset 8, 8 bytes)".
#pragma once

#include "absl/status/statusor.h"
#include "core/cloud/label_map.h"
#include "core/cloud/point_cloud.h"
#include "percept/v1/cloud.pb.h"
#include "percept/v1/model.pb.h"

namespace percept::cloud {

void ToProto(const PointCloud& cloud, v1::PointCloud* message);
absl::StatusOr<PointCloud> FromProto(const v1::PointCloud& message);

void ToProto(const LabelMap& map, v1::LabelMap* message);
absl::StatusOr<LabelMap> FromProto(const v1::LabelMap& message);

void ToProto(const Eigen::Isometry3d& pose, v1::Pose* message);
Eigen::Isometry3d FromProto(const v1::Pose& message);

}  // namespace percept::cloud
