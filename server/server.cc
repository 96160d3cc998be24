#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include <chrono>

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "server/base/status.h"

namespace percept::server {
namespace {

constexpr int kIoThreads = 2;
constexpr int kIoQueue = 64;

std::string HostOf(const std::string& listen) {
  const auto colon = listen.rfind(':');
  return colon == std::string::npos ? listen : listen.substr(0, colon);
}

}  // namespace

absl::Status ServerConfig::Validate() const {
  const auto positive = [](int value, absl::string_view name) {
    return value >= 1
               ? absl::OkStatus()
               : absl::InvalidArgumentError(absl::StrCat(name, ": must be >= 1, got ", value));
  };
  if (listen.find(':') == std::string::npos) {
    return absl::InvalidArgumentError(absl::StrCat("listen: '", listen, "' is not host:port"));
  }
  if (model_store.empty()) return absl::InvalidArgumentError("model_store: required");
  for (const auto& [value, name] : {std::pair{workers, "workers"},
                                    {max_message_mb, "max_message_mb"},
                                    {max_model_mb, "max_model_mb"},
                                    {max_concurrent_jobs, "max_concurrent_jobs"},
                                    {upload_memory_mb, "upload_memory_mb"},
                                    {upload_ttl_s, "upload_ttl_s"}}) {
    if (auto status = positive(value, name); !status.ok()) return status;
  }
  if (max_message_mb > 2047) return absl::InvalidArgumentError("max_message_mb: must be < 2048");
  if (max_queued_requests < 0 || max_queued_jobs < 0) {
    return absl::InvalidArgumentError("max_queued_requests, max_queued_jobs: must be >= 0");
  }
  if (store_poll_s < 0) return absl::InvalidArgumentError("store_poll_s: must be >= 0");
  if (max_points < 1) return absl::InvalidArgumentError("max_points: must be >= 1");
  if (!(shutdown_grace_s >= 0)) return absl::InvalidArgumentError("shutdown_grace_s: must be >= 0");
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Server>> Server::Start(const ServerConfig& config) {
  if (auto status = config.Validate(); !status.ok()) return status;
  std::unique_ptr<Server> server(new Server());
  server->config_ = config;
  auto roots = DataRoots::Create(config.data_roots);
  if (!roots.ok()) return roots.status();
  server->data_roots_ = *std::move(roots);
  ModelStore::Options store_options;
  store_options.root = config.model_store;
  if (config.store_poll_s > 0) store_options.keep_tmp_younger_than = std::chrono::hours(1);
  auto store = ModelStore::Open(std::move(store_options));
  if (!store.ok()) return store.status();
  server->store_ = *std::move(store);
  const std::filesystem::path jobs_dir = config.jobs_dir.empty()
                                             ? server->store_->root() / ".jobs"
                                             : std::filesystem::path(config.jobs_dir);
  auto jobs = JobManager::Open({.records_dir = jobs_dir,
                                .max_concurrent = config.max_concurrent_jobs,
                                .max_queued = config.max_queued_jobs});
  if (!jobs.ok()) return jobs.status();
  server->jobs_ = *std::move(jobs);
  server->compute_ =
      std::make_unique<WorkerPool>("compute", config.workers, config.max_queued_requests);
  server->io_ = std::make_unique<WorkerPool>("io", kIoThreads, kIoQueue);
  server->uploads_ = std::make_unique<UploadStore>(
      UploadStore::Options{.memory_bytes = static_cast<size_t>(config.upload_memory_mb) << 20,
                           .ttl = std::chrono::seconds(config.upload_ttl_s)});
  server->service_ = std::make_unique<PerceptionService>(Services{
      .store = server->store_.get(),
      .jobs = server->jobs_.get(),
      .data_roots = &server->data_roots_,
      .compute = server->compute_.get(),
      .io = server->io_.get(),
      .max_model_bytes = static_cast<size_t>(config.max_model_mb) << 20,
      .uploads = server->uploads_.get(),
      .max_points = static_cast<size_t>(config.max_points),
  });

  auto credentials = MakeServerCredentials(config.tls);
  if (!credentials.ok()) return credentials.status();
  if (!config.auth_tokens_file.empty()) {
    auto auth = TokenAuth::FromFile(config.auth_tokens_file);
    if (!auth.ok()) return Annotate(auth.status(), "auth_tokens_file");
    server->auth_ = *std::move(auth);
    if (config.tls.cert.empty()) {
      spdlog::warn(
          "perceptd: bearer tokens over plaintext gRPC travel unencrypted; set --tls-cert");
    }
  }
  InstallTokenAuth(server->auth_.get());

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen, *credentials, &server->port_);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, kKeepaliveTimeMs);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, kKeepaliveTimeoutMs);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS,
                             kMinClientPingMs);
  builder.SetMaxReceiveMessageSize(config.max_message_mb << 20);
  // Responses are the server's own (a Label response grows with the cloud,
  // which may have come by UploadCloud); only requests are limited.
  builder.SetMaxSendMessageSize(-1);
  builder.RegisterService(server->service_.get());
  server->grpc_ = builder.BuildAndStart();
  if (!server->grpc_ || server->port_ == 0) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", config.listen));
  }
  server->address_ = absl::StrCat(HostOf(config.listen), ":", server->port_);
  auto* health = server->grpc_->GetHealthCheckService();
  health->SetServingStatus("", false);
  health->SetServingStatus(v1::Perception::service_full_name(), false);
  server->loader_ = std::thread([s = server.get()] { s->LoadModels(); });
  server->maintainer_ = std::thread([s = server.get()] { s->Maintain(); });
  server->collector_ = Metrics::Global().AddCollector([s = server.get()] { return s->Gauges(); });
  if (!config.metrics_listen.empty()) {
    auto http =
        HttpEndpoint::Start(config.metrics_listen, [s = server.get()] { return s->ready(); });
    if (!http.ok()) return http.status();
    server->http_ = *std::move(http);
  }
  return server;
}

bool Server::ready() const {
  std::lock_guard lock(mu_);
  return serving_ && !shut_down_;
}

std::vector<Metrics::Gauge> Server::Gauges() const {
  using Gauge = Metrics::Gauge;
  Gauge queued{"percept_queue_depth", "Requests waiting for a worker, by pool.", {}};
  Gauge by_lane{"percept_lane_queue_depth",
                "Requests waiting for a worker, by pool and lane (one lane per RPC).",
                {}};
  Gauge busy{"percept_pool_busy_threads", "Workers running a request, by pool.", {}};
  for (const WorkerPool* pool : {compute_.get(), io_.get()}) {
    if (pool == nullptr) continue;
    queued.samples.push_back({{{"pool", pool->name()}}, static_cast<double>(pool->queued())});
    for (const auto& [lane, depth] : pool->QueuedByLane()) {
      if (lane.empty()) continue;
      by_lane.samples.push_back(
          {{{"pool", pool->name()}, {"lane", lane}}, static_cast<double>(depth)});
    }
    busy.samples.push_back({{{"pool", pool->name()}}, static_cast<double>(pool->busy())});
  }
  Gauge jobs{"percept_jobs", "Training jobs known to the server, by state.", {}};
  std::map<std::string, int> by_state;
  for (int state = v1::Job::QUEUED; state <= v1::Job::CANCELLED; ++state) {
    by_state[v1::Job::State_Name(static_cast<v1::Job::State>(state))] = 0;
  }
  if (jobs_) {
    for (const v1::Job& job : jobs_->List()) ++by_state[v1::Job::State_Name(job.state())];
  }
  for (const auto& [state, n] : by_state) jobs.samples.push_back({{{"state", state}}, double(n)});
  Gauge models{"percept_model_versions", "Stored model versions, by state (READY: loaded).", {}};
  std::map<std::string, int> versions;
  for (int state = v1::ModelInfo::READY; state <= v1::ModelInfo::FAILED; ++state) {
    versions[v1::ModelInfo::State_Name(static_cast<v1::ModelInfo::State>(state))] = 0;
  }
  for (const VersionPtr& v : store_->List(true))
    ++versions[v1::ModelInfo::State_Name(v->info.state())];
  for (const auto& [state, n] : versions) models.samples.push_back({{{"state", state}}, double(n)});
  return {
      queued,
      by_lane,
      busy,
      jobs,
      models,
      {"percept_uploads", "Clouds held from UploadCloud.", {{{}, double(uploads_->count())}}},
      {"percept_upload_bytes",
       "Bytes held or reserved by uploads.",
       {{{}, double(uploads_->bytes_used())}}},
      {"percept_ready", "1 when the server is ready (readiness).", {{{}, ready() ? 1.0 : 0.0}}}};
}

void Server::Maintain() {
  auto next_rescan = std::chrono::steady_clock::now();
  std::unique_lock lock(mu_);
  while (!shut_down_) {
    serving_cv_.wait_for(lock, std::chrono::seconds(1));
    if (shut_down_) break;
    const bool rescan =
        serving_ && config_.store_poll_s > 0 && std::chrono::steady_clock::now() >= next_rescan;
    lock.unlock();
    if (const int dropped = uploads_->Sweep(); dropped > 0) {
      spdlog::info("perceptd: {} uploads expired", dropped);
    }
    if (rescan) {
      store_->Rescan(stop_loading_);
      next_rescan = std::chrono::steady_clock::now() + std::chrono::seconds(config_.store_poll_s);
    }
    lock.lock();
  }
}

void Server::LoadModels() {
  store_->LoadAll(stop_loading_);
  std::lock_guard lock(mu_);
  if (shut_down_) return;
  auto* health = grpc_->GetHealthCheckService();
  health->SetServingStatus("", true);
  health->SetServingStatus(v1::Perception::service_full_name(), true);
  serving_ = true;
  serving_cv_.notify_all();
  spdlog::info("perceptd: serving on {} ({} model versions)", address_, store_->List(true).size());
}

void Server::WaitUntilServing() {
  std::unique_lock lock(mu_);
  serving_cv_.wait(lock, [this] { return serving_ || shut_down_; });
}

void Server::Shutdown() {
  {
    std::lock_guard lock(mu_);
    if (shut_down_ || !grpc_) return;
    shut_down_ = true;
    serving_cv_.notify_all();
  }
  spdlog::info("perceptd: shutting down (grace {} s)", config_.shutdown_grace_s);
  Metrics::Global().RemoveCollector(collector_);
  if (InstalledTokenAuth() == auth_.get()) InstallTokenAuth(nullptr);
  grpc_->GetHealthCheckService()->Shutdown();
  stop_loading_.Cancel();
  jobs_->Shutdown("server shutting down");
  const auto grace = std::chrono::duration_cast<std::chrono::system_clock::duration>(
      std::chrono::duration<double>(config_.shutdown_grace_s));
  grpc_->Shutdown(std::chrono::system_clock::now() + grace);
  if (loader_.joinable()) loader_.join();
  if (maintainer_.joinable()) maintainer_.join();
  http_.reset();
  jobs_.reset();
  compute_.reset();
  io_.reset();
  spdlog::info("perceptd: stopped");
}

Server::~Server() { Shutdown(); }

}  // namespace percept::server
