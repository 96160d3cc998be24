#include "server/handlers/call.h"

#include <algorithm>
#include <atomic>

#include <spdlog/spdlog.h>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "server/base/status.h"
#include "server/metrics/metrics.h"
#include "server/security/token_auth.h"

namespace percept::server {
namespace {

constexpr char kRequestIdKey[] = "x-request-id";

std::string RequestId(const grpc::CallbackServerContext& context) {
  const auto& metadata = context.client_metadata();
  if (const auto it = metadata.find(kRequestIdKey); it != metadata.end()) {
    const absl::string_view given(it->second.data(), it->second.size());
    const bool printable = std::all_of(given.begin(), given.end(), [](char c) {
      return absl::ascii_isgraph(static_cast<unsigned char>(c));
    });
    if (!given.empty() && given.size() <= 64 && printable) return std::string(given);
  }
  static std::atomic<uint64_t> next{1};
  return absl::StrCat("r", next.fetch_add(1));
}

absl::Status Authenticate(const grpc::CallbackServerContext& context, absl::string_view rpc) {
  const TokenAuth* auth = InstalledTokenAuth();
  if (auth == nullptr) return absl::OkStatus();
  const auto& metadata = context.client_metadata();
  const auto it = metadata.find("authorization");
  if (it == metadata.end()) return auth->Check("", rpc);
  return auth->Check(absl::string_view(it->second.data(), it->second.size()), rpc);
}

CancelToken TokenFor(std::chrono::system_clock::time_point deadline) {
  if (deadline == std::chrono::system_clock::time_point::max()) return CancelToken();
  const auto left = deadline - std::chrono::system_clock::now();
  return CancelToken::WithDeadline(
      std::chrono::steady_clock::now() +
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(left));
}

}  // namespace

CallScope::CallScope(grpc::CallbackServerContext* context, absl::string_view rpc)
    : rpc_(rpc),
      peer_(context->peer()),
      id_(RequestId(*context)),
      deadline_(context->deadline()),
      start_(std::chrono::steady_clock::now()),
      cancel_(TokenFor(deadline_)),
      auth_(Authenticate(*context, rpc)) {
  context->AddInitialMetadata(kRequestIdKey, id_);
  Metrics::Global().Started(rpc_);
}

absl::Status CallScope::CancelledStatus() const {
  if (std::chrono::system_clock::now() >= deadline_) {
    return absl::DeadlineExceededError(absl::StrCat(rpc_, ": deadline exceeded"));
  }
  return absl::CancelledError(absl::StrCat(rpc_, ": cancelled by the client"));
}

grpc::Status CallScope::Finish(absl::Status status) {
  if (absl::IsCancelled(status) && cancel_.Cancelled()) status = CancelledStatus();
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  Metrics::Global().Finished(rpc_, status.code(), ms / 1000);
  const auto code = absl::StatusCodeToString(status.code());
  const bool server_fault =
      absl::IsInternal(status) || absl::IsUnknown(status) || absl::IsDataLoss(status);
  if (status.ok()) {
    spdlog::info("rpc={} id={} model={} peer={} status=OK ms={:.1f}", rpc_, id_, model_, peer_, ms);
  } else {
    spdlog::log(server_fault ? spdlog::level::err : spdlog::level::info,
                "rpc={} id={} model={} peer={} status={} ms={:.1f} error=\"{}\"", rpc_, id_, model_,
                peer_, code, ms, absl::StrReplaceAll(status.message(), {{"\n", " "}, {"\"", "'"}}));
  }
  return ToGrpcStatus(status);
}

grpc::ServerUnaryReactor* UnaryCall::Start(grpc::CallbackServerContext* context,
                                           absl::string_view rpc, WorkerPool* pool, Body body) {
  auto* call = new UnaryCall(context, rpc);
  if (!call->scope_.Authorize().ok()) {
    call->Finish(call->scope_.Finish(call->scope_.Authorize()));
  } else if (pool == nullptr) {
    call->Run(body);
  } else if (!pool->TrySubmit(std::string_view(rpc.data(), rpc.size()),
                              [call, body = std::move(body)] { call->Run(body); })) {
    call->Finish(call->scope_.Finish(absl::ResourceExhaustedError(
        absl::StrCat("server busy: the ", pool->name(), " queue for ", rpc, " is full (",
                     pool->queued(std::string_view(rpc.data(), rpc.size())),
                     " requests waiting); retry later"))));
  }
  return call;
}

void UnaryCall::Run(const Body& body) {
  absl::Status status = scope_.cancel().Cancelled()
                            ? scope_.CancelledStatus()
                            : CatchExceptions(scope_.rpc(), [&] { return body(scope_); });
  Finish(scope_.Finish(std::move(status)));
}

}  // namespace percept::server
