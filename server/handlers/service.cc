#include "server/handlers/service.h"

namespace percept::server {

using grpc::CallbackServerContext;

grpc::ServerUnaryReactor* PerceptionService::Train(CallbackServerContext* c,
                                                   const v1::TrainRequest* request,
                                                   v1::Job* response) {
  return UnaryCall::Start(c, "Train", s_.io, [this, request, response](CallScope& call) {
    call.set_model(request->model_name());
    return handlers::Train(s_, *request, response);
  });
}

grpc::ServerUnaryReactor* PerceptionService::GetJob(CallbackServerContext* c,
                                                    const v1::GetJobRequest* request,
                                                    v1::Job* response) {
  return UnaryCall::Start(c, "GetJob", nullptr, [this, request, response](CallScope&) {
    return handlers::GetJob(s_, *request, response);
  });
}

grpc::ServerUnaryReactor* PerceptionService::ListJobs(CallbackServerContext* c,
                                                      const v1::ListJobsRequest* request,
                                                      v1::ListJobsResponse* response) {
  return UnaryCall::Start(c, "ListJobs", nullptr, [this, request, response](CallScope&) {
    return handlers::ListJobs(s_, *request, response);
  });
}

grpc::ServerWriteReactor<v1::Job>* PerceptionService::WatchJob(CallbackServerContext* c,
                                                               const v1::GetJobRequest* request) {
  return handlers::WatchJob(s_, c, *request);
}

grpc::ServerUnaryReactor* PerceptionService::CancelJob(CallbackServerContext* c,
                                                       const v1::GetJobRequest* request,
                                                       v1::Job* response) {
  return UnaryCall::Start(c, "CancelJob", s_.io, [this, request, response](CallScope&) {
    return handlers::CancelJob(s_, *request, response);
  });
}

grpc::ServerUnaryReactor* PerceptionService::ListModels(CallbackServerContext* c,
                                                        const v1::ListModelsRequest* request,
                                                        v1::ListModelsResponse* response) {
  return UnaryCall::Start(c, "ListModels", nullptr, [this, request, response](CallScope&) {
    return handlers::ListModels(s_, *request, response);
  });
}

grpc::ServerUnaryReactor* PerceptionService::GetModel(CallbackServerContext* c,
                                                      const v1::ModelRef* request,
                                                      v1::ModelInfo* response) {
  return UnaryCall::Start(c, "GetModel", nullptr, [this, request, response](CallScope& call) {
    return handlers::GetModel(s_, *request, response, call);
  });
}

grpc::ServerUnaryReactor* PerceptionService::DeleteModel(CallbackServerContext* c,
                                                         const v1::DeleteModelRequest* request,
                                                         v1::DeleteModelResponse* response) {
  return UnaryCall::Start(c, "DeleteModel", s_.io, [this, request, response](CallScope& call) {
    return handlers::DeleteModel(s_, *request, response, call);
  });
}

grpc::ServerWriteReactor<v1::ModelChunk>* PerceptionService::ExportModel(
    CallbackServerContext* c, const v1::ModelRef* request) {
  return handlers::ExportModel(s_, c, *request);
}

grpc::ServerReadReactor<v1::ModelChunk>* PerceptionService::ImportModel(CallbackServerContext* c,
                                                                        v1::ModelInfo* response) {
  return handlers::ImportModel(s_, c, response);
}

grpc::ServerUnaryReactor* PerceptionService::Label(CallbackServerContext* c,
                                                   const v1::LabelRequest* request,
                                                   v1::LabelResponse* response) {
  return UnaryCall::Start(c, "Label", s_.compute, [this, request, response](CallScope& call) {
    return handlers::Label(s_, *request, response, call);
  });
}

grpc::ServerUnaryReactor* PerceptionService::CompleteOcclusions(
    CallbackServerContext* c, const v1::CompleteOcclusionsRequest* request,
    v1::CompleteOcclusionsResponse* response) {
  return UnaryCall::Start(c, "CompleteOcclusions", s_.compute,
                          [this, request, response](CallScope& call) {
                            return handlers::CompleteOcclusions(s_, *request, response, call);
                          });
}

grpc::ServerUnaryReactor* PerceptionService::Categorize(CallbackServerContext* c,
                                                        const v1::CategorizeRequest* request,
                                                        v1::CategorizeResponse* response) {
  return UnaryCall::Start(c, "Categorize", s_.compute, [this, request, response](CallScope& call) {
    return handlers::Categorize(s_, *request, response, call);
  });
}

grpc::ServerUnaryReactor* PerceptionService::Localize(CallbackServerContext* c,
                                                      const v1::LocalizeRequest* request,
                                                      v1::LocalizeResponse* response) {
  return UnaryCall::Start(c, "Localize", s_.compute, [this, request, response](CallScope& call) {
    return handlers::Localize(s_, *request, response, call);
  });
}

grpc::ServerReadReactor<v1::CloudChunk>* PerceptionService::UploadCloud(CallbackServerContext* c,
                                                                        v1::Upload* response) {
  return handlers::UploadCloud(s_, c, response);
}

grpc::ServerUnaryReactor* PerceptionService::DeleteUpload(CallbackServerContext* c,
                                                          const v1::DeleteUploadRequest* request,
                                                          v1::DeleteUploadResponse*) {
  return UnaryCall::Start(c, "DeleteUpload", nullptr, [this, request](CallScope&) {
    return handlers::DeleteUpload(s_, *request);
  });
}

}  // namespace percept::server
