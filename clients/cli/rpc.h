// Talking to perceptd from the CLI: the channel, deadlines, the health check
// and how failures become messages and exit codes. Every command returns an
// exit code: 0 success, 1 usage error, 2 server or RPC error, 3 local file
// error, so that scripts can tell "the server said no" from "my file is bad".
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "percept/v1/perception.grpc.pb.h"

namespace percept::cli {

enum ExitCode : int { kOk = 0, kUsage = 1, kRpcError = 2, kFileError = 3 };

// Deadlines, seconds: control RPCs answer at once; labeling and uploads of
// large clouds may take minutes.
inline constexpr double kControlDeadline = 30;
inline constexpr double kWorkDeadline = 600;

// Options shared by every subcommand that talks to the server.
struct Globals {
  std::string server = "127.0.0.1:50051";  // --server, or env PERCEPT_SERVER.
};

// How a client reaches perceptd beyond its address. From the environment
// (FromEnvironment) for the CLI; tests fill it in.
struct ChannelOptions {
  std::string tls_ca = "";           // PERCEPT_TLS_CA: PEM roots; set: TLS.
  std::string tls_cert = "";         // PERCEPT_TLS_CERT: client certificate (mutual TLS).
  std::string tls_key = "";          // PERCEPT_TLS_KEY: its private key.
  std::string tls_server_name = "";  // PERCEPT_TLS_SERVER_NAME: name the certificate must carry.
  std::string token_file = "";       // PERCEPT_TOKEN_FILE: first line is the bearer token.
  static ChannelOptions FromEnvironment();
};

// Channel arguments every client of perceptd uses: no message size limits
// (the server enforces its own and answers RESOURCE_EXHAUSTED), the service
// config of clients/service_config.json (round-robin over every address the
// target resolves to; up to 5 attempts with backoff on UNAVAILABLE for the
// idempotent RPCs, with a retry buffer large enough for big requests), and
// keepalive pings every kClientKeepaliveMs (dead peers on lossy links are
// noticed within kClientKeepaliveMs + kClientKeepaliveTimeoutMs).
inline constexpr int kClientKeepaliveMs = 20'000;
inline constexpr int kClientKeepaliveTimeoutMs = 10'000;
grpc::ChannelArguments ClientChannelArguments();
// The JSON of clients/service_config.json, compiled in.
const char* ServiceConfigJson();

// A channel to `target` (host:port, dns:///host:port, or
// ipv4:a:p1,b:p2,... for several replicas) with ClientChannelArguments,
// TLS per `options` and the bearer token sent as "authorization" metadata
// on every call. NOT_FOUND naming the variable when a file is unreadable.
absl::StatusOr<std::shared_ptr<grpc::Channel>> OpenChannel(const std::string& target,
                                                           const ChannelOptions& options);
// With ChannelOptions::FromEnvironment(); prints the error and exits with
// kFileError when a file it names is unreadable (for the CLI's commands).
std::shared_ptr<grpc::Channel> OpenChannel(const std::string& target);
std::unique_ptr<v1::Perception::Stub> Connect(const std::string& target);

void SetDeadline(grpc::ClientContext& context, double seconds);

// grpc.health.v1.Health/Check for `service` ("" is the whole server). On
// success `serving_status` is the ServingStatus name, e.g. "SERVING".
grpc::Status CheckHealth(const std::shared_ptr<grpc::Channel>& channel, const std::string& service,
                         std::string* serving_status);

// Streams `cloud` to the server by UploadCloud (a header with its layout,
// size and SHA-256, then its data in `chunk_bytes` pieces) and returns the
// server's Upload, whose upload_id a CloudSource can name until it expires.
// For clouds over the server's unary limit (--max-message-mb, 64 MiB).
inline constexpr size_t kUploadChunkBytes = size_t{2} << 20;
grpc::Status UploadCloud(v1::Perception::Stub& stub, const v1::PointCloud& cloud,
                         v1::Upload* upload, size_t chunk_bytes = kUploadChunkBytes);

// Downloads a stored model (ExportModel) as serialized v1::Model bytes.
grpc::Status DownloadModel(v1::Perception::Stub& stub, const v1::ModelRef& ref, std::string* bytes);

// Print "error: CODE: message" on stderr and return the matching exit code.
int Fail(const grpc::Status& status);  // kRpcError
int Fail(const absl::Status& status, int code = kFileError);
int UsageError(absl::string_view message);  // kUsage

// "NOT_FOUND", "UNAVAILABLE", ...
std::string CodeName(grpc::StatusCode code);

// "name" or "name:version" (version >= 1).
absl::StatusOr<v1::ModelRef> ParseModelRef(const std::string& text);
std::string FormatModelRef(const v1::ModelRef& ref);

// A ModelKind by its enum name, case-insensitively, '-' read as '_'
// ("pointwise", "AMN", "rgbd-mrf").
absl::StatusOr<v1::ModelKind> ParseKind(const std::string& text);
std::string KindName(v1::ModelKind kind);  // Lower case: "pointwise".

}  // namespace percept::cli
