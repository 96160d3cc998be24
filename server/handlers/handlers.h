// One handler per RPC of percept.v1.Perception. A handler checks its
// request, converts it, calls the store, the job manager or a model's
// runtime, and fills the response; it returns a status (status.h says what
// each code means) and never throws past UnaryCall. service.cc registers
// them all and chooses where each runs (worker pool or inline).
#pragma once

#include <cstddef>
#include <memory>
#include "absl/strings/string_view.h"

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"
#include "percept/v1/perception.pb.h"
#include "server/base/data_roots.h"
#include "server/base/worker_pool.h"
#include "server/handlers/call.h"
#include "server/jobs/job_manager.h"
#include "server/store/model_store.h"
#include "server/uploads/upload_store.h"

namespace percept::server {

// What the handlers work with; owned by the Server, outliving every call.
struct Services {
  ModelStore* store = nullptr;
  JobManager* jobs = nullptr;
  const DataRoots* data_roots = nullptr;
  WorkerPool* compute = nullptr;   // Perception work: decoding clouds, labeling.
  WorkerPool* io = nullptr;        // Store writes, job submission.
  size_t max_model_bytes = 0;      // ImportModel's limit.
  UploadStore* uploads = nullptr;  // Clouds streamed by UploadCloud; null: none accepted.
  size_t max_points = 0;           // Points per cloud (any source); 0: no limit.
};

namespace handlers {

absl::Status Train(const Services& s, const v1::TrainRequest& request, v1::Job* response);
absl::Status GetJob(const Services& s, const v1::GetJobRequest& request, v1::Job* response);
absl::Status ListJobs(const Services& s, const v1::ListJobsRequest& request,
                      v1::ListJobsResponse* response);
absl::Status CancelJob(const Services& s, const v1::GetJobRequest& request, v1::Job* response);
// Streams the job now and after every change until it finishes.
grpc::ServerWriteReactor<v1::Job>* WatchJob(const Services& s, grpc::CallbackServerContext* context,
                                            const v1::GetJobRequest& request);

absl::Status ListModels(const Services& s, const v1::ListModelsRequest& request,
                        v1::ListModelsResponse* response);
absl::Status GetModel(const Services& s, const v1::ModelRef& request, v1::ModelInfo* response,
                      CallScope& call);
absl::Status DeleteModel(const Services& s, const v1::DeleteModelRequest& request,
                         v1::DeleteModelResponse* response, CallScope& call);
// The serialized Model in chunks of at most kModelChunkBytes; the first
// chunk carries the info.
grpc::ServerWriteReactor<v1::ModelChunk>* ExportModel(const Services& s,
                                                      grpc::CallbackServerContext* context,
                                                      const v1::ModelRef& request);
// Concatenates the chunks (at most max_model_bytes), checks they are a
// loadable Model and commits it as a new version of the first chunk's
// info.name.
grpc::ServerReadReactor<v1::ModelChunk>* ImportModel(const Services& s,
                                                     grpc::CallbackServerContext* context,
                                                     v1::ModelInfo* response);
inline constexpr size_t kModelChunkBytes = 1 << 20;

absl::Status Label(const Services& s, const v1::LabelRequest& request, v1::LabelResponse* response,
                   CallScope& call);
// The table, the objects on it and each one's category posterior, by a BLN
// model (categorize.cc). A model of another kind is FAILED_PRECONDITION;
// images of another role, or whose size disagrees with their intrinsics,
// INVALID_ARGUMENT naming images[i].
absl::Status Categorize(const Services& s, const v1::CategorizeRequest& request,
                        v1::CategorizeResponse* response, CallScope& call);
// Detections, poses and match quality D by a CASCADE model (localize.cc).
// A model of another kind is FAILED_PRECONDITION; a cloud without a
// reflectance (or intensity) field, an unknown object_classes entry or a
// bad option INVALID_ARGUMENT naming it.
absl::Status Localize(const Services& s, const v1::LocalizeRequest& request,
                      v1::LocalizeResponse* response, CallScope& call);
// Labels the cloud with request.model (any kind that labels points) or
// takes request.labels with class_names, then completes the classes named
// by options["classes"] (default every class; the other options are
// core/completion's Options keys): entities, sub-classes, prototypes,
// per-entity poses and fit errors, and the completed scene as meshes and
// points (fields label, entity).
absl::Status CompleteOcclusions(const Services& s, const v1::CompleteOcclusionsRequest& request,
                                v1::CompleteOcclusionsResponse* response, CallScope& call);

// Streams a cloud into s.uploads: the header first (layout with empty
// data, size_bytes = height * row_step, sha256 of the data), then the data
// in chunks. INVALID_ARGUMENT for a bad header, too many or too few bytes, a
// digest mismatch, more than s.max_points points or no finite point;
// RESOURCE_EXHAUSTED when the upload memory is full.
grpc::ServerReadReactor<v1::CloudChunk>* UploadCloud(const Services& s,
                                                     grpc::CallbackServerContext* context,
                                                     v1::Upload* response);
absl::Status DeleteUpload(const Services& s, const v1::DeleteUploadRequest& request);

// The stored model a perception request names (NOT_FOUND, UNAVAILABLE while
// it loads, INVALID_ARGUMENT for a bad reference), recorded on `call` as
// "name:version" for the logs.
absl::StatusOr<VersionPtr> ResolveModel(const Services& s, const v1::ModelRef& ref,
                                        CallScope& call);

// The cloud a perception request names, decoded and checked: inline (layout
// validated), server_path (confined to the data roots) or upload_id (a
// cloud held by s.uploads, shared, not copied; NOT_FOUND once expired).
// INVALID_ARGUMENT for an empty cloud, one without a single finite point or
// one of more than s.max_points points. Messages start with `field`.
absl::StatusOr<std::shared_ptr<const cloud::PointCloud>> ResolveCloud(const Services& s,
                                                                      const v1::CloudSource& source,
                                                                      absl::string_view field);
// The same as a copy, for handlers that change the cloud.
absl::StatusOr<cloud::PointCloud> ReadCloudSource(const Services& s, const v1::CloudSource& source,
                                                  absl::string_view field);
// Without Services: inline and server_path only (upload_id is
// FAILED_PRECONDITION), no point limit. Kept for handlers written against
// it; prefer the overload above.
absl::StatusOr<cloud::PointCloud> ReadCloudSource(const v1::CloudSource& source,
                                                  const DataRoots& roots, absl::string_view field);

// Non-empty and at least one finite point; messages start with `field`.
absl::Status CheckCloud(const cloud::PointCloud& cloud, absl::string_view field);

}  // namespace handlers
}  // namespace percept::server
