// Localize: detections of known objects and their 6-DoF poses with the
// match quality D (cascade paper), by a CASCADE model. The cloud is a laser
// scan with a `reflectance` (or `intensity`) field and the laser's pose as
// its sensor origin; request options override the model's detection and
// matching options (core/localize/params.h); object_classes restricts the
// classes searched.
#include <chrono>
#include <map>

#include "absl/strings/str_cat.h"
#include "core/localize/model_proto.h"
#include "core/localize/params.h"
#include "server/handlers/handlers.h"
#include "server/kinds/kind.h"

namespace percept::server::handlers {
namespace {

double Since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void SetPose(const Eigen::Isometry3d& pose, v1::Pose* out) {
  out->mutable_position()->set_x(pose.translation().x());
  out->mutable_position()->set_y(pose.translation().y());
  out->mutable_position()->set_z(pose.translation().z());
  const Eigen::Quaterniond q(pose.linear());
  out->mutable_orientation()->set_w(q.w());
  out->mutable_orientation()->set_x(q.x());
  out->mutable_orientation()->set_y(q.y());
  out->mutable_orientation()->set_z(q.z());
}

// The point model's box in the object frame, posed.
void SetBox(const cloud::Points& model, const Eigen::Isometry3d& pose, v1::Box* box) {
  if (model.empty()) return;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (const auto& p : model) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector3d centre = pose * ((lo + hi) / 2).cast<double>();
  const Eigen::Vector3d half = ((hi - lo) / 2).cast<double>();
  box->mutable_center()->set_x(centre.x());
  box->mutable_center()->set_y(centre.y());
  box->mutable_center()->set_z(centre.z());
  box->mutable_half_extents()->set_x(half.x());
  box->mutable_half_extents()->set_y(half.y());
  box->mutable_half_extents()->set_z(half.z());
  const Eigen::Quaterniond q(pose.linear());
  box->mutable_orientation()->set_w(q.w());
  box->mutable_orientation()->set_x(q.x());
  box->mutable_orientation()->set_y(q.y());
  box->mutable_orientation()->set_z(q.z());
}

// The classes of `all` that `names` lists (all when empty).
absl::StatusOr<std::vector<localize::ClassModel>> Classes(
    const std::vector<localize::ClassModel>& all,
    const google::protobuf::RepeatedPtrField<std::string>& names) {
  if (names.empty()) return all;
  std::vector<localize::ClassModel> out;
  for (int i = 0; i < names.size(); ++i) {
    const localize::ClassModel* found = nullptr;
    for (const auto& c : all)
      if (c.object.name == names[i]) found = &c;
    if (found == nullptr) {
      std::string known;
      for (const auto& c : all) known += (known.empty() ? "" : ", ") + c.object.name;
      return absl::InvalidArgumentError(absl::StrCat(
          "object_classes[", i, "]: the model has no class '", names[i], "' (it has ", known, ")"));
    }
    out.push_back(*found);
  }
  return out;
}

void Fill(const std::vector<localize::ClassModel>& classes, const localize::LocalizeResult& result,
          v1::LocalizeResponse* response) {
  for (const localize::Localized& l : result.objects) {
    v1::Detection* d = response->add_detections();
    d->set_object_class(l.name);
    d->set_view(static_cast<uint32_t>(l.view));
    d->mutable_image_box()->set_x(l.box.x);
    d->mutable_image_box()->set_y(l.box.y);
    d->mutable_image_box()->set_width(l.box.width);
    d->mutable_image_box()->set_height(l.box.height);
    d->set_neighbors(static_cast<uint32_t>(l.neighbors));
    d->set_inliers(static_cast<uint32_t>(l.points));
    d->set_localized(l.localized);
    if (!l.localized) continue;
    SetPose(l.pose, d->mutable_pose());
    for (const auto& c : classes)
      if (c.object.label == l.label) SetBox(c.points, l.pose, d->mutable_box());
    d->set_quality(l.fitness);
    d->set_icp_error(l.rms);
    d->set_d(l.d);
    d->set_d_mu(l.mu);
    d->set_d_sigma(l.sigma);
  }
}

}  // namespace

absl::Status Localize(const Services& s, const v1::LocalizeRequest& request,
                      v1::LocalizeResponse* response, CallScope& call) {
  const auto start = std::chrono::steady_clock::now();
  auto version = ResolveModel(s, request.model(), call);
  if (!version.ok()) return version.status();
  const v1::ModelInfo& info = (*version)->info;
  const std::string model = absl::StrCat(info.name(), ":", info.version());
  const localize::LocalizerModel* localizer = (*version)->runtime->localizer();
  if (localizer == nullptr) {
    return absl::FailedPreconditionError(absl::StrCat("Localize: model '", model, "' is of kind ",
                                                      kinds::KindName(info.kind()),
                                                      "; Localize needs a CASCADE model"));
  }
  localize::LocalizeOptions options = localizer->options;
  const localize::OptionMap overrides(request.options().begin(), request.options().end());
  if (auto status = localize::SetLocalizeOptions(overrides, &options); !status.ok())
    return absl::InvalidArgumentError(absl::StrCat("options: ", status.message()));
  auto classes = Classes(localizer->classes, request.object_classes());
  if (!classes.ok()) return classes.status();
  const auto decode = std::chrono::steady_clock::now();
  auto cloud = ReadCloudSource(s, request.cloud(), "cloud");
  if (!cloud.ok()) return cloud.status();
  if (cloud->empty()) return absl::InvalidArgumentError("cloud: the cloud has no points");
  if (!cloud->HasField("reflectance") && !cloud->HasField("intensity"))
    return absl::InvalidArgumentError(
        "cloud: Localize needs a 'reflectance' (or 'intensity') field: the reflectance cascades "
        "run on the rendered reflectance image");
  const double decode_s = Since(decode);
  auto result = localize::Localize(*classes, *cloud, options, call.cancel());
  if (!result.ok()) return result.status();
  *response->mutable_model() = info;
  Fill(*classes, *result, response);
  auto& seconds = *response->mutable_timing()->mutable_seconds();
  seconds["decode"] = decode_s;
  seconds["render"] = result->timings.render_ms / 1e3;
  seconds["detect"] = result->timings.detect_ms / 1e3;
  seconds["raycast"] = result->timings.raycast_ms / 1e3;
  seconds["match"] = result->timings.match_ms / 1e3;
  seconds["evaluate"] = result->timings.evaluate_ms / 1e3;
  seconds["total"] = Since(start);
  return absl::OkStatus();
}

}  // namespace percept::server::handlers
