// perceptd: flags (or a config file) into a ServerConfig, start the server,
// print the bound address, run until SIGTERM or SIGINT, shut down gracefully.
#include <pthread.h>

#include <csignal>
#include <iostream>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "server/server.h"

namespace {

// Blocks the shutdown signals in this thread and every thread it starts, so
// that only WaitForShutdownSignal receives them.
sigset_t BlockShutdownSignals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  return signals;
}

int WaitForShutdownSignal(const sigset_t& signals) {
  int signal = 0;
  while (sigwait(&signals, &signal) != 0) {
  }
  return signal;
}

}  // namespace

int main(int argc, char** argv) {
  percept::server::ServerConfig config;
  std::string log_level = "info";
  CLI::App app{"perceptd: the percept perception service (gRPC percept.v1.Perception)"};
  app.set_config("--config", "", "Read these options from an INI or TOML file");
  app.add_option("--listen", config.listen,
                 "Address to listen on, host:port (port 0: any free port)")
      ->capture_default_str();
  app.add_option("--model-store", config.model_store, "Model store directory")
      ->capture_default_str();
  app.add_option("--data-root", config.data_roots,
                 "Directory whose files clients may name (repeatable)");
  app.add_option("--workers", config.workers, "Threads for perception work")->capture_default_str();
  app.add_option("--max-queued-requests", config.max_queued_requests,
                 "Requests of one RPC waiting for a worker before RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--max-message-mb", config.max_message_mb,
                 "Largest unary request message, MiB (larger clouds: UploadCloud)")
      ->capture_default_str();
  app.add_option("--max-points", config.max_points, "Most points in one cloud, any source")
      ->capture_default_str();
  app.add_option("--upload-memory-mb", config.upload_memory_mb,
                 "Memory for clouds uploaded by streaming, MiB")
      ->capture_default_str();
  app.add_option("--upload-ttl-s", config.upload_ttl_s, "Seconds an uploaded cloud stays usable")
      ->capture_default_str();
  app.add_option("--max-model-mb", config.max_model_mb, "Largest imported model, MiB")
      ->capture_default_str();
  app.add_option("--max-concurrent-jobs", config.max_concurrent_jobs,
                 "Training jobs running at once")
      ->capture_default_str();
  app.add_option("--max-queued-jobs", config.max_queued_jobs,
                 "Training jobs waiting before RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--shutdown-grace-s", config.shutdown_grace_s,
                 "Seconds in-flight calls get at shutdown")
      ->capture_default_str();
  app.add_option("--metrics-listen", config.metrics_listen,
                 "host:port of the HTTP port with /metrics, /healthz, /readyz (empty: none)")
      ->capture_default_str();
  app.add_option("--tls-cert", config.tls.cert, "PEM certificate chain: serve TLS");
  app.add_option("--tls-key", config.tls.key, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca", config.tls.client_ca,
                 "PEM CA bundle: require client certificates it signed (mutual TLS)");
  app.add_option("--auth-tokens-file", config.auth_tokens_file,
                 "File of '<token> reader|admin' lines: require bearer tokens");
  app.add_option("--store-poll-s", config.store_poll_s,
                 "Seconds between rescans of a model store shared by replicas (0: none)")
      ->capture_default_str();
  app.add_option("--jobs-dir", config.jobs_dir,
                 "Training job records (default MODEL_STORE/.jobs; one per replica)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  CLI11_PARSE(app, argc, argv);

  spdlog::set_default_logger(spdlog::stderr_color_mt("perceptd"));
  spdlog::set_level(spdlog::level::from_str(log_level));

  const sigset_t signals = BlockShutdownSignals();
  auto server = percept::server::Server::Start(config);
  if (!server.ok()) {
    std::cerr << "perceptd: " << server.status().message() << "\n";
    return 1;
  }
  std::cout << "perceptd listening on " << (*server)->address() << std::endl;
  if ((*server)->metrics_port() > 0) {
    std::cout << "perceptd metrics on port " << (*server)->metrics_port() << std::endl;
  }
  const int signal = WaitForShutdownSignal(signals);
  spdlog::info("perceptd: received {}", signal == SIGTERM ? "SIGTERM" : "SIGINT");
  (*server)->Shutdown();
  return 0;
}
