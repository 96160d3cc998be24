// CompleteOcclusions: label the cloud with a model (or take the caller's
// labels), then core/completion (amn paper, section 3).
#include <algorithm>
#include <chrono>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/cloud/proto_convert.h"
#include "core/completion/completion.h"
#include "server/base/status.h"
#include "server/handlers/handlers.h"
#include "server/kinds/kind.h"

namespace percept::server::handlers {
namespace {

struct Labeled {
  std::vector<int32_t> labels;
  std::vector<std::string> class_names;
  v1::ModelInfo model;
};

absl::StatusOr<Labeled> ModelLabels(const Services& s, const v1::CompleteOcclusionsRequest& request,
                                    const cloud::PointCloud& cloud, CallScope& call) {
  auto version = ResolveModel(s, request.model(), call);
  if (!version.ok()) return version.status();
  const v1::ModelInfo& info = (*version)->info;
  if (!(*version)->runtime->CanLabel()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "CompleteOcclusions: model '", info.name(), ":", info.version(), "' is of kind ",
        kinds::KindName(info.kind()), ", which cannot label points; give an AMN model or labels"));
  }
  auto labeling = (*version)->runtime->Label(cloud, call.cancel());
  if (!labeling.ok()) return labeling.status();
  return Labeled{
      std::move(labeling->labels), {info.class_names().begin(), info.class_names().end()}, info};
}

absl::StatusOr<Labeled> GivenLabels(const v1::CompleteOcclusionsRequest& request, size_t points) {
  if (static_cast<size_t>(request.labels_size()) != points) {
    return absl::InvalidArgumentError(
        absl::StrCat("labels: ", request.labels_size(), " labels for ", points, " points"));
  }
  if (request.class_names().empty()) {
    return absl::InvalidArgumentError("class_names: name the classes the labels index");
  }
  for (int32_t label : request.labels()) {
    if (label < -1 || label >= request.class_names_size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("labels: ", label, " is not in [-1, ", request.class_names_size(), ")"));
    }
  }
  return Labeled{{request.labels().begin(), request.labels().end()},
                 {request.class_names().begin(), request.class_names().end()},
                 {}};
}

// options["classes"]: comma-separated class names to complete (default
// every class); the remaining options go to completion::Options.
absl::StatusOr<std::vector<int32_t>> ClassesToComplete(std::map<std::string, std::string>& options,
                                                       const std::vector<std::string>& names) {
  std::vector<int32_t> classes;
  const auto it = options.find("classes");
  if (it == options.end()) {
    for (size_t k = 0; k < names.size(); ++k) classes.push_back(static_cast<int32_t>(k));
    return classes;
  }
  for (absl::string_view name : absl::StrSplit(it->second, ',', absl::SkipEmpty())) {
    const auto found = std::find(names.begin(), names.end(), name);
    if (found == names.end()) {
      return absl::InvalidArgumentError(absl::StrCat("options.classes: unknown class '", name,
                                                     "' (classes: ", absl::StrJoin(names, ", "),
                                                     ")"));
    }
    classes.push_back(static_cast<int32_t>(found - names.begin()));
  }
  options.erase(it);
  if (classes.empty()) return absl::InvalidArgumentError("options.classes: no class named");
  return classes;
}

void ToProto(const completion::TriangleMesh& mesh, const std::string& label, v1::Mesh* out) {
  for (const auto& v : mesh.vertices) {
    out->add_vertices(v.x()), out->add_vertices(v.y()), out->add_vertices(v.z());
  }
  for (const auto& t : mesh.triangles) {
    out->add_triangles(t[0]), out->add_triangles(t[1]), out->add_triangles(t[2]);
  }
  out->set_label(label);
}

void ToProto(const completion::OrientedBox& box, v1::Box* out) {
  const Eigen::Vector3f c = box.frame.translation();
  const Eigen::Quaternionf q(box.frame.linear());
  out->mutable_center()->set_x(c.x()), out->mutable_center()->set_y(c.y());
  out->mutable_center()->set_z(c.z());
  out->mutable_half_extents()->set_x(box.size.x() / 2);
  out->mutable_half_extents()->set_y(box.size.y() / 2);
  out->mutable_half_extents()->set_z(box.size.z() / 2);
  out->mutable_orientation()->set_x(q.x()), out->mutable_orientation()->set_y(q.y());
  out->mutable_orientation()->set_z(q.z()), out->mutable_orientation()->set_w(q.w());
}

void FillResponse(const completion::Result& result, const std::vector<std::string>& names,
                  v1::CompleteOcclusionsResponse* response) {
  for (const auto& e : result.entities) {
    v1::Entity* out = response->add_entities();
    out->set_id(e.id);
    out->set_label(e.label);
    out->set_subclass(e.subclass);
    out->mutable_point_indices()->Assign(e.indices.begin(), e.indices.end());
    ToProto(e.box, out->mutable_box());
    cloud::ToProto(e.prototype_to_entity.cast<double>(), out->mutable_prototype_to_entity());
    out->set_match_error(e.match_error);
    ToProto(result.meshes[e.id], names[e.label], response->add_meshes());
  }
  for (const auto& p : result.prototypes) {
    v1::Prototype* out = response->add_prototypes();
    out->set_label(p.label);
    out->set_subclass(p.subclass);
    cloud::ToProto(cloud::FromPoints(p.points), out->mutable_points());
    ToProto(p.mesh, names[p.label], out->mutable_mesh());
    out->mutable_entity_ids()->Assign(p.entities.begin(), p.entities.end());
  }
  cloud::PointCloud completed = cloud::FromPoints(result.points);
  auto with_label = cloud::WithField(completed, "label", cloud::DataType::kInt32,
                                     {result.labels.begin(), result.labels.end()});
  auto with_entity = cloud::WithField(*with_label, "entity", cloud::DataType::kInt32,
                                      {result.entity.begin(), result.entity.end()});
  cloud::ToProto(*with_entity, response->mutable_completed());
  *response->mutable_class_names() = {names.begin(), names.end()};
}

}  // namespace

absl::Status CompleteOcclusions(const Services& s, const v1::CompleteOcclusionsRequest& request,
                                v1::CompleteOcclusionsResponse* response, CallScope& call) {
  const auto start = std::chrono::steady_clock::now();
  const bool has_model = !request.model().name().empty();
  if (has_model == !request.labels().empty()) {
    return absl::InvalidArgumentError(
        "model, labels: give a model to label the cloud, or labels, not both");
  }
  auto cloud = ResolveCloud(s, request.cloud(), "cloud");
  if (!cloud.ok()) return cloud.status();
  auto points = cloud::ReadPoints(**cloud);
  if (!points.ok()) return points.status();
  const auto label_start = std::chrono::steady_clock::now();
  auto labeled =
      has_model ? ModelLabels(s, request, **cloud, call) : GivenLabels(request, (*cloud)->size());
  if (!labeled.ok()) return labeled.status();
  const double label_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - label_start).count();
  std::map<std::string, std::string> params(request.options().begin(), request.options().end());
  auto classes = ClassesToComplete(params, labeled->class_names);
  if (!classes.ok()) return classes.status();
  auto options = completion::Options::FromParameters(params);
  if (!options.ok()) return Annotate(options.status(), "options");
  // The cloud's sensor origin is the viewpoint for the veil filter
  // (completion.h); the identity is PCD's default, taken as "not known".
  if (!(*cloud)->sensor_origin.isApprox(Eigen::Isometry3d::Identity())) {
    options->viewpoint = (*cloud)->sensor_origin.translation().cast<float>();
  }
  auto result = completion::Complete(*points, labeled->labels, *classes, *options, call.cancel());
  if (!result.ok()) return result.status();

  FillResponse(*result, labeled->class_names, response);
  if (has_model) *response->mutable_model() = labeled->model;
  auto& seconds = *response->mutable_timing()->mutable_seconds();
  seconds.insert(result->seconds.begin(), result->seconds.end());
  if (has_model) seconds["label"] = label_s;
  seconds["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return absl::OkStatus();
}

}  // namespace percept::server::handlers
