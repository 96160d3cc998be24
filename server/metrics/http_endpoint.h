// perceptd's plain-HTTP side port (cpp-httplib): what Prometheus scrapes
// and what load balancers without gRPC health checks probe.
//   GET /metrics  Metrics::Global().Render(), text/plain; version=0.0.4
//   GET /healthz  200 "ok" while the process serves HTTP at all (liveness)
//   GET /readyz   200 "ready" once every stored model has been loaded, 503
//                 before that and once shutdown began (readiness). Loading a
//                 new version later (a commit, a version another replica
//                 wrote) does not make it unready: the old version serves.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"

namespace httplib {
class Server;
}

namespace percept::server {

class HttpEndpoint {
 public:
  // Listens on `listen` ("host:port", port 0 picks a free one) and serves
  // from a thread of its own. `ready` answers /readyz.
  static absl::StatusOr<std::unique_ptr<HttpEndpoint>> Start(const std::string& listen,
                                                             std::function<bool()> ready);
  ~HttpEndpoint();  // Stops serving and joins.

  int port() const { return port_; }

 private:
  HttpEndpoint() = default;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace percept::server
