#include "clients/cli/rpc.h"

#include <openssl/sha.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <future>

#include <google/protobuf/wrappers.pb.h>
#include <grpcpp/generic/generic_stub.h>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"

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

std::shared_ptr<grpc::Channel> OpenChannel(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

std::unique_ptr<v1::Perception::Stub> Connect(const std::string& address) {
  return v1::Perception::NewStub(OpenChannel(address));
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
