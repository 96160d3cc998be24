// Security of perceptd: bearer tokens (UNAUTHENTICATED / PERMISSION_DENIED
// on unary and streaming RPCs, health without a token, no token in any log
// line), TLS and mutual TLS with certificates made by the openssl CLI at
// test time, and the channel options of clients/cli/rpc.h.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <string>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "clients/cli/rpc.h"
#include "server/security/token_auth.h"
#include "server/server.h"
#include "tests/server/test_util.h"

namespace percept::server {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::Message;
using testing::TempDir;
using testing::TinyPointwiseModel;
using testing::TwoPlanes;

constexpr char kReader[] = "reader-token-0123456789abcdef";
constexpr char kAdmin[] = "admin-token-fedcba9876543210";

TEST(TokenAuthTest, ParsesTheFileAndNamesBadLinesWithoutQuotingTokens) {
  auto auth = TokenAuth::FromText(
      absl::StrCat("# comment\n", kReader, " reader\n\n", kAdmin, "   admin  # the operator\n"));
  ASSERT_TRUE(auth.ok()) << auth.status();
  EXPECT_EQ((*auth)->size(), 2u);
  for (const std::string& bad : {std::string("short reader\n"), absl::StrCat(kReader, " root\n"),
                                 absl::StrCat(kReader, "\n"), std::string("# nothing\n"),
                                 absl::StrCat(kReader, "\xff\xfe reader\n")}) {
    const auto status = TokenAuth::FromText(bad).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_FALSE(absl::StrContains(status.message(), kReader)) << status.message();
  }
  EXPECT_EQ(TokenAuth::FromFile("/nonexistent/tokens").status().code(),
            absl::StatusCode::kNotFound);
}

TEST(TokenAuthTest, ChecksTokensAndRoles) {
  auto auth = *TokenAuth::FromText(absl::StrCat(kReader, " reader\n", kAdmin, " admin\n"));
  const auto bearer = [](absl::string_view token) { return absl::StrCat("Bearer ", token); };
  EXPECT_TRUE(auth->Check(bearer(kReader), "Label").ok());
  EXPECT_TRUE(auth->Check(bearer(kAdmin), "Label").ok());
  EXPECT_TRUE(auth->Check(bearer(kAdmin), "Train").ok());
  EXPECT_EQ(auth->Check(bearer(kReader), "Train").code(), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(auth->Check(bearer(kReader), "DeleteModel").code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(auth->Check("", "Label").code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(auth->Check(kReader, "Label").code(), absl::StatusCode::kUnauthenticated)
      << "no Bearer scheme";
  const std::string almost = bearer(std::string(kReader).substr(0, sizeof(kReader) - 2));
  const absl::Status wrong = auth->Check(almost, "Label");
  EXPECT_EQ(wrong.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_FALSE(absl::StrContains(wrong.message(), "reader-token")) << wrong.message();
}

// Runs `command` with /bin/sh; true on exit status 0.
bool Shell(const std::string& command) { return std::system(command.c_str()) == 0; }

class SecureServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    {
      ModelStore::Options options;
      options.root = dir_.path() / "store";
      auto store = *ModelStore::Open(std::move(options));
      ASSERT_TRUE(store->Commit("tiny", TinyPointwiseModel(2)).ok());
    }
    testing::WriteFile(tokens_, absl::StrCat(kReader, " reader\n", kAdmin, " admin\n"));
    log_sink_ = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_);
    previous_logger_ = spdlog::default_logger();
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("test", log_sink_));
    spdlog::set_level(spdlog::level::trace);
  }

  void TearDown() override {
    server_.reset();
    spdlog::set_default_logger(previous_logger_);
    spdlog::set_level(spdlog::level::warn);
  }

  void Start(const std::function<void(ServerConfig&)>& configure) {
    ServerConfig config;
    config.listen = "127.0.0.1:0";
    config.model_store = (dir_.path() / "store").string();
    config.shutdown_grace_s = 1;
    configure(config);
    auto server = Server::Start(config);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    server_->WaitUntilServing();
  }

  // Makes a CA, a server certificate for localhost/127.0.0.1 and a client
  // certificate signed by the CA, plus a client certificate of another CA.
  void MakeCertificates() {
    const std::string d = dir_.path().string();
    const std::string ec = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    testing::WriteFile(dir_.path() / "san.ext", "subjectAltName=DNS:localhost,IP:127.0.0.1\n");
    const std::string script = absl::StrCat(
        "set -e; cd ", d, "; exec >openssl.log 2>&1;", " openssl req -x509 ", ec,
        " -keyout ca.key -out ca.pem -days 2 -subj /CN=test-ca;", " openssl req -x509 ", ec,
        " -keyout other.key -out other.pem -days 2 -subj /CN=other;",
        " for who in server client stranger; do openssl req ", ec,
        " -keyout $who.key -out $who.csr -subj /CN=localhost; done;",
        " openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial",
        " -extfile san.ext -out server.pem -days 2;",
        " openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial",
        " -out client.pem -days 2;",
        " openssl x509 -req -in stranger.csr -CA other.pem -CAkey other.key -CAcreateserial",
        " -out stranger.pem -days 2");
    ASSERT_TRUE(Shell(script)) << "openssl failed; see " << d << "/openssl.log";
  }

  std::string File(const std::string& name) const { return (dir_.path() / name).string(); }

  grpc::StatusCode LabelCode(const cli::ChannelOptions& options) {
    auto channel = cli::OpenChannel(server_->address(), options);
    EXPECT_TRUE(channel.ok()) << channel.status();
    if (!channel.ok()) return grpc::StatusCode::UNKNOWN;
    auto stub = v1::Perception::NewStub(*channel);
    v1::LabelRequest request;
    request.mutable_model()->set_name("tiny");
    *request.mutable_cloud()->mutable_cloud() = Message(TwoPlanes(1));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 10s);
    v1::LabelResponse response;
    return stub->Label(&context, request, &response).error_code();
  }

  cli::ChannelOptions WithToken(const std::string& token) {
    const fs::path file =
        dir_.path() / absl::StrCat("token-", token.size(), "-", token.substr(0, 1));
    testing::WriteFile(file, token + "\n");
    return {.token_file = file.string()};
  }

  TempDir dir_;
  fs::path tokens_ = dir_.path() / "tokens.txt";
  std::ostringstream log_;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> log_sink_;
  std::shared_ptr<spdlog::logger> previous_logger_;
  std::unique_ptr<Server> server_;
};

TEST_F(SecureServerTest, BearerTokensGateEveryRpcButHealth) {
  Start([this](ServerConfig& c) { c.auth_tokens_file = tokens_.string(); });
  EXPECT_EQ(LabelCode({}), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(LabelCode(WithToken("wrong-token-0123456789abcdef")),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(LabelCode(WithToken(kReader)), grpc::StatusCode::OK);
  EXPECT_EQ(LabelCode(WithToken(kAdmin)), grpc::StatusCode::OK);

  auto reader = v1::Perception::NewStub(*cli::OpenChannel(server_->address(), WithToken(kReader)));
  auto admin = v1::Perception::NewStub(*cli::OpenChannel(server_->address(), WithToken(kAdmin)));
  auto nobody = v1::Perception::NewStub(*cli::OpenChannel(server_->address(), {}));
  v1::DeleteModelRequest remove;
  remove.mutable_model()->set_name("nothing-here");
  v1::DeleteModelResponse removed;
  {
    grpc::ClientContext context;
    EXPECT_EQ(reader->DeleteModel(&context, remove, &removed).error_code(),
              grpc::StatusCode::PERMISSION_DENIED);
  }
  {
    grpc::ClientContext context;
    EXPECT_EQ(admin->DeleteModel(&context, remove, &removed).error_code(),
              grpc::StatusCode::NOT_FOUND)
        << "admin gets through to the handler";
  }
  {
    grpc::ClientContext context;
    v1::Upload upload;
    auto writer = nobody->UploadCloud(&context, &upload);
    writer->WritesDone();
    EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    grpc::ClientContext context;
    v1::ModelRef ref;
    ref.set_name("tiny");
    auto stream = nobody->ExportModel(&context, ref);
    v1::ModelChunk chunk;
    EXPECT_FALSE(stream->Read(&chunk));
    EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    grpc::ClientContext context;
    v1::GetJobRequest request;
    request.set_id("j1");
    auto stream = nobody->WatchJob(&context, request);
    v1::Job job;
    EXPECT_FALSE(stream->Read(&job));
    EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    grpc::ClientContext context;
    v1::ModelInfo info;
    auto writer = reader->ImportModel(&context, &info);
    writer->WritesDone();
    EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::PERMISSION_DENIED);
  }
  std::string serving;
  ASSERT_TRUE(cli::CheckHealth(*cli::OpenChannel(server_->address(), {}), "", &serving).ok());
  EXPECT_EQ(serving, "SERVING");

  server_.reset();
  const std::string log = log_.str();
  EXPECT_TRUE(absl::StrContains(log, "status=UNAUTHENTICATED")) << log;
  EXPECT_TRUE(absl::StrContains(log, "status=PERMISSION_DENIED"));
  for (const char* secret : {kReader, kAdmin, "wrong-token"}) {
    EXPECT_FALSE(absl::StrContains(log, secret)) << "a token leaked into the log";
  }
}

TEST_F(SecureServerTest, TlsServesOnlyClientsThatTrustItsCertificate) {
  MakeCertificates();
  Start(
      [this](ServerConfig& c) { c.tls = {.cert = File("server.pem"), .key = File("server.key")}; });
  EXPECT_EQ(LabelCode({.tls_ca = File("ca.pem")}), grpc::StatusCode::OK);
  EXPECT_EQ(LabelCode({.tls_ca = File("ca.pem"), .tls_server_name = "localhost"}),
            grpc::StatusCode::OK);
  EXPECT_EQ(LabelCode({}), grpc::StatusCode::UNAVAILABLE) << "plaintext client";
  EXPECT_EQ(LabelCode({.tls_ca = File("other.pem")}), grpc::StatusCode::UNAVAILABLE)
      << "a client that trusts another CA";
  server_.reset();
  EXPECT_FALSE(absl::StrContains(log_.str(), "PRIVATE KEY"));
}

TEST_F(SecureServerTest, MutualTlsRequiresAClientCertificateOfTheCa) {
  MakeCertificates();
  Start([this](ServerConfig& c) {
    c.tls = {.cert = File("server.pem"), .key = File("server.key"), .client_ca = File("ca.pem")};
    c.auth_tokens_file = tokens_.string();
  });
  cli::ChannelOptions good = WithToken(kReader);
  good.tls_ca = File("ca.pem");
  good.tls_cert = File("client.pem");
  good.tls_key = File("client.key");
  EXPECT_EQ(LabelCode(good), grpc::StatusCode::OK);
  cli::ChannelOptions no_token = good;
  no_token.token_file.clear();
  EXPECT_EQ(LabelCode(no_token), grpc::StatusCode::UNAUTHENTICATED);
  cli::ChannelOptions no_cert = good;
  no_cert.tls_cert.clear();
  EXPECT_EQ(LabelCode(no_cert), grpc::StatusCode::UNAVAILABLE);
  cli::ChannelOptions stranger = good;
  stranger.tls_cert = File("stranger.pem");
  stranger.tls_key = File("stranger.key");
  EXPECT_EQ(LabelCode(stranger), grpc::StatusCode::UNAVAILABLE);
}

TEST(ServerConfigTest, SecurityOptionsAreChecked) {
  TempDir dir;
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.model_store = (dir.path() / "store").string();
  config.tls.cert = (dir.path() / "missing.pem").string();
  EXPECT_EQ(Server::Start(config).status().code(), absl::StatusCode::kInvalidArgument)
      << "cert without key";
  config.tls.key = (dir.path() / "missing.key").string();
  EXPECT_EQ(Server::Start(config).status().code(), absl::StatusCode::kNotFound);
  config.tls = {.client_ca = (dir.path() / "ca.pem").string()};
  EXPECT_EQ(Server::Start(config).status().code(), absl::StatusCode::kInvalidArgument);
  config.tls = {};
  config.auth_tokens_file = (dir.path() / "none.txt").string();
  EXPECT_EQ(Server::Start(config).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(
      cli::OpenChannel("127.0.0.1:1", {.token_file = config.auth_tokens_file}).status().code(),
      absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace percept::server
