#include "core/cloud/proto_convert.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"

namespace percept::cloud {
namespace {

constexpr int kMinDataType = static_cast<int>(DataType::kInt8);
constexpr int kMaxDataType = static_cast<int>(DataType::kFloat64);

absl::StatusOr<Field> FieldFromProto(const v1::PointField& message, int index) {
  const int type = message.datatype();
  if (type < kMinDataType || type > kMaxDataType) {
    return absl::InvalidArgumentError(absl::StrCat("cloud.fields[", index,
                                                   "].datatype: unknown datatype ", type,
                                                   " of field '", message.name(), "'"));
  }
  return Field{message.name(), message.offset(), static_cast<DataType>(type),
               message.count() == 0 ? 1u : message.count()};
}

bool IsFinite(const v1::Pose& pose) {
  const auto& p = pose.position();
  const auto& q = pose.orientation();
  return Eigen::Vector3d(p.x(), p.y(), p.z()).allFinite() &&
         Eigen::Vector4d(q.x(), q.y(), q.z(), q.w()).allFinite();
}

}  // namespace

void ToProto(const PointCloud& cloud, v1::PointCloud* message) {
  message->Clear();
  message->set_frame_id(cloud.frame_id);
  message->set_height(cloud.height);
  message->set_width(cloud.width);
  for (const Field& field : cloud.fields) {
    v1::PointField* f = message->add_fields();
    f->set_name(field.name);
    f->set_offset(field.offset);
    f->set_datatype(static_cast<v1::PointField::DataType>(field.datatype));
    f->set_count(field.count);
  }
  message->set_is_bigendian(false);
  message->set_point_step(cloud.point_step);
  message->set_row_step(cloud.row_step);
  message->set_data(cloud.data.data(), cloud.data.size());
  message->set_is_dense(cloud.is_dense);
  ToProto(cloud.sensor_origin, message->mutable_sensor_origin());
  message->set_stamp_ns(cloud.stamp_ns);
}

absl::StatusOr<PointCloud> FromProto(const v1::PointCloud& message) {
  if (message.is_bigendian()) {
    return absl::InvalidArgumentError("cloud.is_bigendian: big-endian data is not supported");
  }
  if (!IsFinite(message.sensor_origin())) {
    return absl::InvalidArgumentError("cloud.sensor_origin: not finite");
  }
  PointCloud cloud;
  cloud.frame_id = message.frame_id();
  cloud.height = message.height();
  cloud.width = message.width();
  for (int i = 0; i < message.fields_size(); ++i) {
    absl::StatusOr<Field> field = FieldFromProto(message.fields(i), i);
    if (!field.ok()) return field.status();
    cloud.fields.push_back(*std::move(field));
  }
  cloud.point_step = message.point_step();
  cloud.row_step = message.row_step();
  cloud.data.assign(message.data().begin(), message.data().end());
  cloud.is_dense = message.is_dense();
  cloud.sensor_origin = FromProto(message.sensor_origin());
  cloud.stamp_ns = message.stamp_ns();
  if (absl::Status status = cloud.Validate(); !status.ok()) return status;
  return cloud;
}

void ToProto(const LabelMap& map, v1::LabelMap* message) {
  message->Clear();
  message->set_name(map.name());
  for (int k = 0; k < map.num_classes(); ++k) {
    v1::LabelClass* c = message->add_classes();
    c->set_name(map.class_names()[k]);
    for (int32_t id : map.SourceIds(k)) c->add_source_ids(id);
  }
}

absl::StatusOr<LabelMap> FromProto(const v1::LabelMap& message) {
  std::vector<std::pair<std::string, std::vector<int32_t>>> classes;
  for (const v1::LabelClass& c : message.classes()) {
    classes.emplace_back(c.name(),
                         std::vector<int32_t>(c.source_ids().begin(), c.source_ids().end()));
  }
  absl::StatusOr<LabelMap> map = LabelMap::FromClasses(message.name(), classes);
  if (!map.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "label_map.classes: ", absl::StripPrefix(map.status().message(), "label map ")));
  }
  return map;
}

void ToProto(const Eigen::Isometry3d& pose, v1::Pose* message) {
  const Eigen::Vector3d t = pose.translation();
  const Eigen::Quaterniond q(pose.rotation());
  message->mutable_position()->set_x(t.x());
  message->mutable_position()->set_y(t.y());
  message->mutable_position()->set_z(t.z());
  message->mutable_orientation()->set_x(q.x());
  message->mutable_orientation()->set_y(q.y());
  message->mutable_orientation()->set_z(q.z());
  message->mutable_orientation()->set_w(q.w());
}

Eigen::Isometry3d FromProto(const v1::Pose& message) {
  const auto& p = message.position();
  const auto& o = message.orientation();
  const Eigen::Quaterniond q(o.w(), o.x(), o.y(), o.z());
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(p.x(), p.y(), p.z());
  const double norm = q.norm();
  if (norm > 0.0 && std::isfinite(norm)) pose.linear() = q.normalized().toRotationMatrix();
  return pose;
}

}  // namespace percept::cloud
