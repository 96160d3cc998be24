#include "clients/cli/rpc.h"

#include <openssl/sha.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <sstream>
#include <vector>

#include <google/protobuf/wrappers.pb.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/support/client_interceptor.h>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/strip.h"
#include "clients/cli/service_config.h"

namespace percept::cli {
namespace {

// grpc.health.v1 HealthCheckRequest {string service = 1} and
// HealthCheckResponse {ServingStatus status = 1} have the wire form of these
// well-known wrappers, which spares the client a copy of health.proto.
using HealthRequest = google::protobuf::StringValue;
using HealthResponse = google::protobuf::Int32Value;

std::string ServingStatusName(int32_t status) {
  switch (status) {
    case 1:
      return "SERVING";
    case 2:
      return "NOT_SERVING";
    case 3:
      return "SERVICE_UNKNOWN";
    default:
      return "UNKNOWN";
  }
}

}  // namespace

namespace {

absl::StatusOr<std::string> ReadFile(const std::string& path, absl::string_view variable) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(variable, ": cannot read ", path));
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Env(const char* name) {
  const char* value = std::getenv(name);
  return value == nullptr ? "" : value;
}

// Adds "authorization: Bearer <token>" to every call's initial metadata.
class TokenInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit TokenInterceptor(std::shared_ptr<const std::string> header)
      : header_(std::move(header)) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->insert({"authorization", *header_});
    }
    methods->Proceed();
  }

 private:
  std::shared_ptr<const std::string> header_;
};

class TokenInterceptorFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit TokenInterceptorFactory(const std::string& token)
      : header_(std::make_shared<const std::string>(absl::StrCat("Bearer ", token))) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new TokenInterceptor(header_);
  }

 private:
  std::shared_ptr<const std::string> header_;
};

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> Credentials(const ChannelOptions& o) {
  if (o.tls_ca.empty()) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions ssl;
  auto ca = ReadFile(o.tls_ca, "PERCEPT_TLS_CA");
  if (!ca.ok()) return ca.status();
  ssl.pem_root_certs = *std::move(ca);
  if (!o.tls_cert.empty()) {
    auto cert = ReadFile(o.tls_cert, "PERCEPT_TLS_CERT");
    if (!cert.ok()) return cert.status();
    auto key = ReadFile(o.tls_key, "PERCEPT_TLS_KEY");
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *std::move(cert);
    ssl.pem_private_key = *std::move(key);
  }
  return grpc::SslCredentials(ssl);
}

}  // namespace

ChannelOptions ChannelOptions::FromEnvironment() {
  return {.tls_ca = Env("PERCEPT_TLS_CA"),
          .tls_cert = Env("PERCEPT_TLS_CERT"),
          .tls_key = Env("PERCEPT_TLS_KEY"),
          .tls_server_name = Env("PERCEPT_TLS_SERVER_NAME"),
          .token_file = Env("PERCEPT_TOKEN_FILE")};
}

const char* ServiceConfigJson() { return kServiceConfigJson; }

grpc::ChannelArguments ClientChannelArguments() {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  args.SetServiceConfigJSON(kServiceConfigJson);
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 1);
  args.SetInt(GRPC_ARG_PER_RPC_RETRY_BUFFER_SIZE, 256 << 20);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, kClientKeepaliveMs);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, kClientKeepaliveTimeoutMs);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  return args;
}

absl::StatusOr<std::shared_ptr<grpc::Channel>> OpenChannel(const std::string& target,
                                                           const ChannelOptions& options) {
  auto credentials = Credentials(options);
  if (!credentials.ok()) return credentials.status();
  grpc::ChannelArguments args = ClientChannelArguments();
  if (!options.tls_server_name.empty()) {
    args.SetSslTargetNameOverride(options.tls_server_name);
  }
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> interceptors;
  if (!options.token_file.empty()) {
    auto text = ReadFile(options.token_file, "PERCEPT_TOKEN_FILE");
    if (!text.ok()) return text.status();
    const std::string token(absl::StripAsciiWhitespace(text->substr(0, text->find('\n'))));
    interceptors.push_back(std::make_unique<TokenInterceptorFactory>(token));
  }
  return grpc::experimental::CreateCustomChannelWithInterceptors(target, *credentials, args,
                                                                 std::move(interceptors));
}

std::shared_ptr<grpc::Channel> OpenChannel(const std::string& target) {
  auto channel = OpenChannel(target, ChannelOptions::FromEnvironment());
  if (!channel.ok()) std::exit(Fail(channel.status(), kFileError));
  return *std::move(channel);
}

std::unique_ptr<v1::Perception::Stub> Connect(const std::string& target) {
  return v1::Perception::NewStub(OpenChannel(target));
}

void SetDeadline(grpc::ClientContext& context, double seconds) {
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
}

grpc::Status CheckHealth(const std::shared_ptr<grpc::Channel>& channel, const std::string& service,
                         std::string* serving_status) {
  grpc::TemplatedGenericStub<HealthRequest, HealthResponse> stub(channel);
  HealthRequest request;
  request.set_value(service);
  HealthResponse response;
  grpc::ClientContext context;
  SetDeadline(context, 5);
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request, &response,
                 [&done](grpc::Status status) { done.set_value(std::move(status)); });
  grpc::Status status = done.get_future().get();
  if (status.ok()) *serving_status = ServingStatusName(response.value());
  return status;
}

namespace {

std::string Sha256Hex(const std::string& bytes) {
  unsigned char digest[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), digest);
  return absl::BytesToHexString(
      absl::string_view(reinterpret_cast<const char*>(digest), sizeof(digest)));
}

}  // namespace

grpc::Status UploadCloud(v1::Perception::Stub& stub, const v1::PointCloud& cloud,
                         v1::Upload* upload, size_t chunk_bytes) {
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  auto writer = stub.UploadCloud(&context, upload);
  v1::CloudChunk chunk;
  v1::CloudHeader& header = *chunk.mutable_header();
  *header.mutable_layout() = cloud;
  header.mutable_layout()->clear_data();
  header.set_size_bytes(cloud.data().size());
  header.set_sha256(Sha256Hex(cloud.data()));
  const std::string& data = cloud.data();
  size_t offset = 0;
  do {
    const size_t size = std::min(chunk_bytes, data.size() - offset);
    chunk.set_data(data.substr(offset, size));
    offset += size;
    if (!writer->Write(chunk)) break;  // The server ended the call; Finish says why.
    chunk.clear_header();
  } while (offset < data.size());
  writer->WritesDone();
  return writer->Finish();
}

grpc::Status DownloadModel(v1::Perception::Stub& stub, const v1::ModelRef& ref,
                           std::string* bytes) {
  grpc::ClientContext context;
  SetDeadline(context, kWorkDeadline);
  auto reader = stub.ExportModel(&context, ref);
  v1::ModelChunk chunk;
  bytes->clear();
  while (reader->Read(&chunk)) bytes->append(chunk.data());
  return reader->Finish();
}

std::string CodeName(grpc::StatusCode code) {
  return absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
}

int Fail(const grpc::Status& status) {
  std::fprintf(stderr, "error: %s: %s\n", CodeName(status.error_code()).c_str(),
               status.error_message().c_str());
  return kRpcError;
}

int Fail(const absl::Status& status, int code) {
  std::fprintf(stderr, "error: %s: %s\n", absl::StatusCodeToString(status.code()).c_str(),
               std::string(status.message()).c_str());
  return code;
}

int UsageError(absl::string_view message) {
  std::fprintf(stderr, "error: %s\n", std::string(message).c_str());
  return kUsage;
}

absl::StatusOr<v1::ModelRef> ParseModelRef(const std::string& text) {
  v1::ModelRef ref;
  const size_t colon = text.rfind(':');
  ref.set_name(text.substr(0, colon));
  if (colon != std::string::npos) {
    uint64_t version = 0;
    if (!absl::SimpleAtoi(text.substr(colon + 1), &version) || version == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("model '", text, "': the version after ':' must be a number >= 1"));
    }
    ref.set_version(version);
  }
  if (ref.name().empty()) {
    return absl::InvalidArgumentError(absl::StrCat("model '", text, "': the name is empty"));
  }
  return ref;
}

std::string FormatModelRef(const v1::ModelRef& ref) {
  return ref.version() ? absl::StrCat(ref.name(), ":", ref.version()) : ref.name();
}

absl::StatusOr<v1::ModelKind> ParseKind(const std::string& text) {
  const std::string name = absl::StrReplaceAll(absl::AsciiStrToUpper(text), {{"-", "_"}});
  v1::ModelKind kind;
  if (v1::ModelKind_Parse(name, &kind) && kind != v1::MODEL_KIND_UNSPECIFIED) return kind;
  std::string known;
  for (int k = v1::ModelKind_MIN + 1; k <= v1::ModelKind_MAX; ++k) {
    if (v1::ModelKind_IsValid(k)) {
      absl::StrAppend(&known, known.empty() ? "" : ", ", KindName(static_cast<v1::ModelKind>(k)));
    }
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown model kind '", text, "'; known kinds: ", known));
}

std::string KindName(v1::ModelKind kind) { return absl::AsciiStrToLower(v1::ModelKind_Name(kind)); }

}  // namespace percept::cli
