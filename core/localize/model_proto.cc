#include "core/localize/model_proto.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/localize/opencv_xml.h"
#include "core/localize/params.h"

namespace percept::localize {
namespace {

void PutPoints(const cloud::Points& points, google::protobuf::RepeatedField<float>* out) {
  out->Reserve(static_cast<int>(3 * points.size()));
  for (const auto& p : points)
    for (int k = 0; k < 3; ++k) out->Add(p[k]);
}

absl::StatusOr<cloud::Points> GetPoints(const google::protobuf::RepeatedField<float>& values,
                                        const std::string& field) {
  if (values.size() % 3 != 0)
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": ", values.size(), " values are not x y z triples"));
  cloud::Points out;
  out.reserve(values.size() / 3);
  for (int i = 0; i < values.size(); i += 3) {
    const Eigen::Vector3f p(values[i], values[i + 1], values[i + 2]);
    if (!p.allFinite())
      return absl::InvalidArgumentError(absl::StrCat(field, ": point ", i / 3, " is not finite"));
    out.push_back(p);
  }
  return out;
}

}  // namespace

absl::Status ToProto(const LocalizerModel& model, v1::CascadeParams* message) {
  message->Clear();
  message->set_version(kCascadeProtoVersion);
  message->set_training_scans(model.training_scans);
  for (const ClassModel& c : model.classes) {
    v1::CascadeClass* out = message->add_classes();
    out->set_name(c.object.name);
    out->set_label(c.object.label);
    out->set_width(c.object.width);
    out->set_height(c.object.height);
    auto depth = OpenCvCascadeXml(c.depth);
    if (!depth.ok()) return depth.status();
    auto reflectance = OpenCvCascadeXml(c.reflectance);
    if (!reflectance.ok()) return reflectance.status();
    out->set_depth_cascade(*std::move(depth));
    out->set_reflectance_cascade(*std::move(reflectance));
    PutPoints(c.points, out->mutable_points());
    PutPoints(c.samples, out->mutable_samples());
  }
  for (const auto& [key, value] : LocalizeOptionsMap(model.options))
    (*message->mutable_options())[key] = value;
  return absl::OkStatus();
}

absl::StatusOr<LocalizerModel> FromProto(const v1::CascadeParams& message) {
  if (message.version() != kCascadeProtoVersion)
    return absl::InvalidArgumentError(absl::StrCat("cascade: version ", message.version(),
                                                   ", this server reads ", kCascadeProtoVersion));
  if (message.classes().empty()) return absl::InvalidArgumentError("cascade: no classes");
  LocalizerModel model;
  model.training_scans = static_cast<int>(message.training_scans());
  const OptionMap options(message.options().begin(), message.options().end());
  if (absl::Status s = SetLocalizeOptions(options, &model.options); !s.ok())
    return absl::InvalidArgumentError(absl::StrCat("cascade options: ", s.message()));
  for (int k = 0; k < message.classes_size(); ++k) {
    const v1::CascadeClass& in = message.classes(k);
    const std::string field = absl::StrCat("cascade classes[", k, "] '", in.name(), "'");
    if (in.name().empty()) return absl::InvalidArgumentError(field + ": no name");
    if (in.width() < 4 || in.height() < 4 || in.width() > 256 || in.height() > 256)
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": window ", in.width(), "x", in.height(), " is not in [4, 256]"));
    ClassModel c;
    c.object = {in.label(), in.name(), static_cast<int>(in.width()), static_cast<int>(in.height())};
    for (int m = 0; m < 2; ++m) {
      const std::string& xml = m == 0 ? in.depth_cascade() : in.reflectance_cascade();
      auto cascade = ParseOpenCvCascade(xml);
      const char* modality = m == 0 ? "depth_cascade" : "reflectance_cascade";
      if (!cascade.ok())
        return absl::InvalidArgumentError(
            absl::StrCat(field, " ", modality, ": ", cascade.status().message()));
      cascade->name = in.name() + (m == 0 ? "/depth" : "/reflectance");
      (m == 0 ? c.depth : c.reflectance) = *std::move(cascade);
    }
    auto points = GetPoints(in.points(), field + " points");
    if (!points.ok()) return points.status();
    auto samples = GetPoints(in.samples(), field + " samples");
    if (!samples.ok()) return samples.status();
    if (!points->empty() && samples->empty())
      return absl::InvalidArgumentError(field + ": a point model without its samples");
    c.points = *std::move(points);
    c.samples = *std::move(samples);
    // Checks the cascades against the window (samples are set, points kept).
    cloud::Points kept = c.points;
    if (absl::Status s = Prepare(&c, model.options.gas, 1e-4); !s.ok())
      return absl::InvalidArgumentError(absl::StrCat(field, ": ", s.message()));
    c.points = std::move(kept);
    for (const ClassModel& other : model.classes)
      if (other.object.name == c.object.name || other.object.label == c.object.label)
        return absl::InvalidArgumentError(field + ": a second class of that name or label");
    model.classes.push_back(std::move(c));
  }
  return model;
}

}  // namespace percept::localize
