// perceptd as a library: the model store, the job manager, the worker pools
// and the gRPC server (percept.v1.Perception, grpc.health.v1, reflection)
// wired together. main.cc adds flags and signals; tests start it in-process
// on 127.0.0.1:0.
//
// Start order: open the store (a directory scan, every version LOADING),
// mark interrupted jobs FAILED, start listening with health NOT_SERVING,
// load the models in the background, then health SERVING for "" and
// "percept.v1.Perception". Requests that arrive before a model is loaded
// get UNAVAILABLE for that model.
//
// Shutdown: health NOT_SERVING first, queued and running jobs cancelled and
// recorded CANCELLED ("server shutting down"), then gRPC shutdown with the
// grace period, after which calls still in flight are cancelled.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "server/base/data_roots.h"
#include "server/base/worker_pool.h"
#include "server/handlers/service.h"
#include "server/jobs/job_manager.h"
#include "server/metrics/http_endpoint.h"
#include "server/metrics/metrics.h"
#include "server/security/credentials.h"
#include "server/security/token_auth.h"
#include "server/store/model_store.h"
#include "server/uploads/upload_store.h"

namespace percept::server {

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";  // host:port; port 0 picks a free one.
  std::string model_store = "./models";
  std::vector<std::string> data_roots;  // Directories clients may name files in.
  int workers = 2;                      // Threads of the compute pool.
  int max_queued_requests = 16;         // Waiting requests per RPC; beyond: RESOURCE_EXHAUSTED.
  int max_message_mb = 64;              // Largest request or response message.
  int max_model_mb = 1024;              // Largest ImportModel stream.
  int max_concurrent_jobs = 1;          // Training jobs running at once.
  int max_queued_jobs = 16;             // Training jobs waiting.
  double shutdown_grace_s = 10;         // In-flight calls get this long at shutdown.
  int upload_memory_mb = 1024;          // Cap on clouds held by UploadCloud, MiB.
  int upload_ttl_s = 600;               // Seconds an uploaded cloud stays usable.
  int64_t max_points = 50'000'000;      // Points per cloud, any source; beyond: INVALID_ARGUMENT.
  // host:port of the HTTP side port with /metrics (Prometheus), /healthz and
  // /readyz (http_endpoint.h); empty: none. Port 0 picks a free one.
  std::string metrics_listen;
  // Transport security (security/credentials.h): TLS with cert + key, mTLS
  // with client_ca as well. Empty: plaintext.
  TlsFiles tls;
  // Bearer tokens (security/token_auth.h); empty: no authentication.
  std::string auth_tokens_file;
  // Seconds between rescans of the model store for versions other replicas
  // committed or deleted (ModelStore::Rescan); 0: no rescans (the store is
  // this server's alone). With rescans, .tmp/ entries younger than an hour
  // survive a start (another replica's commit in progress).
  int store_poll_s = 0;
  // Where training job records live; empty: <model_store>/.jobs. Replicas
  // sharing a store need one each (jobs run on the replica that took them).
  std::string jobs_dir;

  absl::Status Validate() const;  // Names the first bad field.
};

// Keepalive of the gRPC port, for clients on lossy links: the server pings
// a connection idle for kKeepaliveTimeMs and drops it when no answer comes
// within kKeepaliveTimeoutMs; clients may ping as often as every
// kMinClientPingMs, also without calls in flight (the clients of
// clients/service_config.json ping every 20 s).
inline constexpr int kKeepaliveTimeMs = 60'000;
inline constexpr int kKeepaliveTimeoutMs = 20'000;
inline constexpr int kMinClientPingMs = 10'000;

class Server {
 public:
  static absl::StatusOr<std::unique_ptr<Server>> Start(const ServerConfig& config);
  ~Server();  // Shutdown().

  // The address actually bound, "host:port".
  const std::string& address() const { return address_; }
  int port() const { return port_; }
  // The HTTP side port actually bound; 0 without metrics_listen.
  int metrics_port() const { return http_ ? http_->port() : 0; }
  // True from the end of the initial model load until shutdown begins.
  bool ready() const;

  // Blocks until every stored version has been loaded (READY or FAILED) and
  // health reports SERVING.
  void WaitUntilServing();

  void Shutdown();

 private:
  Server() = default;
  void LoadModels();
  // The gauges of /metrics read from this server's parts.
  std::vector<Metrics::Gauge> Gauges() const;
  // Once a second until shutdown: drops expired uploads; every
  // store_poll_s, once serving, rescans the store.
  void Maintain();

  ServerConfig config_;
  std::string address_;
  int port_ = 0;
  DataRoots data_roots_;
  std::unique_ptr<ModelStore> store_;
  std::unique_ptr<JobManager> jobs_;
  std::unique_ptr<WorkerPool> compute_;
  std::unique_ptr<WorkerPool> io_;
  std::unique_ptr<UploadStore> uploads_;
  std::unique_ptr<PerceptionService> service_;
  std::unique_ptr<grpc::Server> grpc_;
  std::unique_ptr<HttpEndpoint> http_;
  std::unique_ptr<TokenAuth> auth_;
  int collector_ = 0;
  std::thread loader_;
  std::thread maintainer_;
  CancelToken stop_loading_;

  mutable std::mutex mu_;
  std::condition_variable serving_cv_;
  bool serving_ = false;
  bool shut_down_ = false;
};

}  // namespace percept::server
