#include <algorithm>
#include <chrono>
#include <memory>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/cloud/io.h"
#include "core/cloud/proto_convert.h"
#include "server/base/status.h"
#include "server/handlers/handlers.h"
#include "server/kinds/kind.h"

namespace percept::server::handlers {
namespace {

class Stopwatch {
 public:
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

absl::Status Prefixed(const absl::Status& status, absl::string_view field) {
  if (absl::StartsWith(status.message(), field)) return status;
  return Annotate(status, field);
}

absl::StatusOr<cloud::PointCloud> FromInline(const v1::PointCloud& message,
                                             absl::string_view field) {
  auto cloud = cloud::FromProto(message);
  if (!cloud.ok()) return Prefixed(cloud.status(), field);
  return cloud;
}

absl::StatusOr<cloud::PointCloud> FromPath(const std::string& path, const DataRoots& roots,
                                           absl::string_view field) {
  const std::string path_field = absl::StrCat(field, ".server_path");
  auto resolved = roots.Resolve(path, path_field);
  if (!resolved.ok()) return resolved.status();
  auto cloud = cloud::ReadCloud(resolved->string());
  if (!cloud.ok()) return Annotate(cloud.status(), path_field);
  return cloud;
}

absl::Status NoCloud(absl::string_view field) {
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": no cloud given (set cloud, server_path or upload_id)"));
}

absl::Status CheckPointCount(size_t points, size_t max_points, absl::string_view field) {
  if (max_points == 0 || points <= max_points) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      field, ": ", points, " points exceed the server's limit of ", max_points, " (--max-points)"));
}

// Decodes and checks an inline or server_path cloud.
absl::StatusOr<std::shared_ptr<const cloud::PointCloud>> Decoded(
    absl::StatusOr<cloud::PointCloud> cloud, size_t max_points, absl::string_view field) {
  if (!cloud.ok()) return cloud.status();
  if (auto status = CheckPointCount(cloud->size(), max_points, field); !status.ok()) return status;
  if (auto status = CheckCloud(*cloud, field); !status.ok()) return status;
  return std::make_shared<const cloud::PointCloud>(*std::move(cloud));
}

}  // namespace

absl::Status CheckCloud(const cloud::PointCloud& cloud, absl::string_view field) {
  if (cloud.empty())
    return absl::InvalidArgumentError(absl::StrCat(field, ": the cloud has no points"));
  auto points = cloud::ReadPoints(cloud);
  if (!points.ok()) return Prefixed(points.status(), field);
  if (cloud::FiniteIndices(*points).empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": none of the ", cloud.size(), " points has finite x, y and z"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const cloud::PointCloud>> ResolveCloud(const Services& s,
                                                                      const v1::CloudSource& source,
                                                                      absl::string_view field) {
  switch (source.source_case()) {
    case v1::CloudSource::kCloud:
      return Decoded(FromInline(source.cloud(), field), s.max_points, field);
    case v1::CloudSource::kServerPath:
      return Decoded(FromPath(source.server_path(), *s.data_roots, field), s.max_points, field);
    case v1::CloudSource::kUploadId: {
      if (s.uploads == nullptr) {
        return absl::FailedPreconditionError(
            absl::StrCat(field, ".upload_id: this server holds no uploads"));
      }
      auto cloud = s.uploads->Get(source.upload_id());
      if (!cloud.ok()) return Annotate(cloud.status(), field);
      return cloud;
    }
    default:
      return NoCloud(field);
  }
}

absl::StatusOr<cloud::PointCloud> ReadCloudSource(const Services& s, const v1::CloudSource& source,
                                                  absl::string_view field) {
  auto cloud = ResolveCloud(s, source, field);
  if (!cloud.ok()) return cloud.status();
  return **cloud;
}

absl::StatusOr<cloud::PointCloud> ReadCloudSource(const v1::CloudSource& source,
                                                  const DataRoots& roots, absl::string_view field) {
  return ReadCloudSource(Services{.data_roots = &roots}, source, field);
}

namespace {

// One Segment per segment id (ascending), with its points and the label of
// its first labeled point (the rgbd kinds label segments uniformly).
void AddSegments(const std::vector<int32_t>& ids, const std::vector<int32_t>& labels,
                 v1::LabelResponse* response) {
  int32_t max_id = -1;
  for (int32_t id : ids) max_id = std::max(max_id, id);
  if (max_id < 0) return;
  std::vector<v1::Segment*> by_id(static_cast<size_t>(max_id) + 1, nullptr);
  std::vector<uint32_t> count(by_id.size(), 0);
  for (int32_t id : ids) {
    if (id >= 0) ++count[id];
  }
  for (size_t id = 0; id < by_id.size(); ++id) {
    if (count[id] == 0) continue;
    by_id[id] = response->add_segments();
    by_id[id]->set_id(static_cast<uint32_t>(id));
    by_id[id]->set_label(-1);
    by_id[id]->mutable_point_indices()->Reserve(static_cast<int>(count[id]));
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < 0) continue;
    v1::Segment* s = by_id[ids[i]];
    s->add_point_indices(static_cast<uint32_t>(i));
    if (s->label() < 0 && labels[i] >= 0) s->set_label(labels[i]);
  }
}

}  // namespace

absl::Status Label(const Services& s, const v1::LabelRequest& request, v1::LabelResponse* response,
                   CallScope& call) {
  const Stopwatch total;
  auto key = ParseModelRef(request.model(), "model");
  if (!key.ok()) return key.status();
  call.set_model(key->ToString());
  if (!request.options().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("options: unknown option '", request.options().begin()->first, "'"));
  }
  auto version = s.store->Resolve(*key);
  if (!version.ok()) return version.status();
  const v1::ModelInfo& info = (*version)->info;
  const std::string model = absl::StrCat(info.name(), ":", info.version());
  call.set_model(model);
  if (!(*version)->runtime->CanLabel()) {
    return absl::FailedPreconditionError(absl::StrCat("model '", model, "' is of kind ",
                                                      kinds::KindName(info.kind()),
                                                      ", which cannot label points"));
  }
  if (!request.images().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("images: model kind ", kinds::KindName(info.kind()), " takes no images"));
  }

  const Stopwatch decode;
  auto cloud = ResolveCloud(s, request.cloud(), "cloud");
  if (!cloud.ok()) return cloud.status();
  const double decode_s = decode.Seconds();

  const Stopwatch label;
  auto labeling = (*version)->runtime->Label(**cloud, call.cancel());
  if (!labeling.ok()) return labeling.status();
  if (labeling->labels.size() != (*cloud)->size() ||
      labeling->confidence.size() != (*cloud)->size()) {
    return absl::InternalError(absl::StrCat("model kind ", kinds::KindName(info.kind()),
                                            " returned ", labeling->labels.size(), " labels for ",
                                            (*cloud)->size(), " points"));
  }
  if (!labeling->segments.empty() && labeling->segments.size() != (*cloud)->size()) {
    return absl::InternalError(absl::StrCat("model kind ", kinds::KindName(info.kind()),
                                            " returned ", labeling->segments.size(),
                                            " segment ids for ", (*cloud)->size(), " points"));
  }
  const double label_s = label.Seconds();

  *response->mutable_model() = info;
  *response->mutable_class_names() = info.class_names();
  response->mutable_labels()->Assign(labeling->labels.begin(), labeling->labels.end());
  response->mutable_confidence()->Assign(labeling->confidence.begin(), labeling->confidence.end());
  AddSegments(labeling->segments, labeling->labels, response);
  if (labeling->semantic_map) *response->mutable_semantic_map() = *labeling->semantic_map;
  auto& seconds = *response->mutable_timing()->mutable_seconds();
  seconds["decode"] = decode_s;
  seconds["label"] = label_s;
  seconds["total"] = total.Seconds();
  return absl::OkStatus();
}

}  // namespace percept::server::handlers
