// percept.v1.Perception on gRPC's callback API: the one place where every
// RPC is registered and assigned where it runs. Perception work runs on the
// compute pool and store writes on the io pool (both bounded: a full queue
// is RESOURCE_EXHAUSTED at once); reads of in-memory state (ListModels,
// GetModel, GetJob, ListJobs) and the streaming RPCs' event handling run on
// gRPC's threads because they never block.
#pragma once

#include "percept/v1/perception.grpc.pb.h"
#include "server/handlers/handlers.h"

namespace percept::server {

class PerceptionService final : public v1::Perception::CallbackService {
 public:
  explicit PerceptionService(Services services) : s_(services) {}

  grpc::ServerUnaryReactor* Train(grpc::CallbackServerContext* context,
                                  const v1::TrainRequest* request, v1::Job* response) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* context,
                                   const v1::GetJobRequest* request, v1::Job* response) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext* context,
                                     const v1::ListJobsRequest* request,
                                     v1::ListJobsResponse* response) override;
  grpc::ServerWriteReactor<v1::Job>* WatchJob(grpc::CallbackServerContext* context,
                                              const v1::GetJobRequest* request) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* context,
                                      const v1::GetJobRequest* request, v1::Job* response) override;

  grpc::ServerUnaryReactor* ListModels(grpc::CallbackServerContext* context,
                                       const v1::ListModelsRequest* request,
                                       v1::ListModelsResponse* response) override;
  grpc::ServerUnaryReactor* GetModel(grpc::CallbackServerContext* context,
                                     const v1::ModelRef* request, v1::ModelInfo* response) override;
  grpc::ServerUnaryReactor* DeleteModel(grpc::CallbackServerContext* context,
                                        const v1::DeleteModelRequest* request,
                                        v1::DeleteModelResponse* response) override;
  grpc::ServerWriteReactor<v1::ModelChunk>* ExportModel(grpc::CallbackServerContext* context,
                                                        const v1::ModelRef* request) override;
  grpc::ServerReadReactor<v1::ModelChunk>* ImportModel(grpc::CallbackServerContext* context,
                                                       v1::ModelInfo* response) override;

  grpc::ServerUnaryReactor* Label(grpc::CallbackServerContext* context,
                                  const v1::LabelRequest* request,
                                  v1::LabelResponse* response) override;
  grpc::ServerUnaryReactor* CompleteOcclusions(grpc::CallbackServerContext* context,
                                               const v1::CompleteOcclusionsRequest* request,
                                               v1::CompleteOcclusionsResponse* response) override;
  grpc::ServerUnaryReactor* Categorize(grpc::CallbackServerContext* context,
                                       const v1::CategorizeRequest* request,
                                       v1::CategorizeResponse* response) override;
  grpc::ServerUnaryReactor* Localize(grpc::CallbackServerContext* context,
                                     const v1::LocalizeRequest* request,
                                     v1::LocalizeResponse* response) override;

  grpc::ServerReadReactor<v1::CloudChunk>* UploadCloud(grpc::CallbackServerContext* context,
                                                       v1::Upload* response) override;
  grpc::ServerUnaryReactor* DeleteUpload(grpc::CallbackServerContext* context,
                                         const v1::DeleteUploadRequest* request,
                                         v1::DeleteUploadResponse* response) override;

 private:
  const Services s_;
};

}  // namespace percept::server
