// What every RPC shares: authentication (the bearer token checked before
// the handler runs), a request id (the client's x-request-id metadata
// when it sends one, echoed back), one log line per request (id, RPC, model,
// peer, status, duration), the call's cancellation as a CancelToken for core
// (it fires when the client cancels or disconnects and when the deadline
// passes), and running a unary handler on a bounded worker pool.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include "absl/strings/string_view.h"

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "core/base/job_context.h"
#include "server/base/worker_pool.h"

namespace percept::server {

class CallScope {
 public:
  CallScope(grpc::CallbackServerContext* context, absl::string_view rpc);

  const std::string& rpc() const { return rpc_; }
  const CancelToken& cancel() const { return cancel_; }
  void Cancel() const { cancel_.Cancel(); }
  // The model the request uses, for the log line ("name:version").
  void set_model(std::string model) { model_ = std::move(model); }

  // OK, or why the caller may not make this call (UNAUTHENTICATED,
  // PERMISSION_DENIED) under the installed TokenAuth (security/token_auth.h).
  const absl::Status& Authorize() const { return auth_; }

  // DEADLINE_EXCEEDED when the deadline has passed, otherwise CANCELLED.
  absl::Status CancelledStatus() const;

  // Ends the request: a CANCELLED status after the token fired becomes
  // CancelledStatus(); logs the request line and returns the gRPC status.
  grpc::Status Finish(absl::Status status);

 private:
  const std::string rpc_;
  const std::string peer_;
  std::string id_;
  std::string model_ = "-";
  std::chrono::system_clock::time_point deadline_;
  std::chrono::steady_clock::time_point start_;
  CancelToken cancel_;
  absl::Status auth_;
};

// The reactor of every unary RPC: checks Authorize(), runs `body` on `pool`
// (inline when pool is null, for RPCs that only read memory) and finishes
// with its status. A full
// queue answers RESOURCE_EXHAUSTED at once; a request whose deadline passed
// while it waited, CANCELLED or DEADLINE_EXCEEDED without running.
class UnaryCall final : public grpc::ServerUnaryReactor {
 public:
  using Body = std::function<absl::Status(CallScope& call)>;

  static grpc::ServerUnaryReactor* Start(grpc::CallbackServerContext* context,
                                         absl::string_view rpc, WorkerPool* pool, Body body);

  void OnCancel() override { scope_.Cancel(); }
  void OnDone() override { delete this; }

 private:
  UnaryCall(grpc::CallbackServerContext* context, absl::string_view rpc) : scope_(context, rpc) {}
  void Run(const Body& body);

  CallScope scope_;
};

}  // namespace percept::server
