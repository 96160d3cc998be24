// Replicas sharing one model store: versions committed through one server
// are served by the other after a rescan, deletions propagate, concurrent
// commits through both never get the same version, and store rescans keep
// the old version serving while the new one loads.
#include <chrono>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/descriptor.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"

#include "clients/cli/rpc.h"
#include "server/server.h"
#include "tests/server/test_util.h"

namespace percept::server {
namespace {
using namespace std::chrono_literals;
using testing::TempDir;
using testing::TinyPointwiseModel;

class SharedStoreTest : public ::testing::Test {
 protected:
  std::unique_ptr<Server> Start(const std::string& jobs) {
    ServerConfig config;
    config.listen = "127.0.0.1:0";
    config.model_store = (dir_.path() / "store").string();
    config.jobs_dir = (dir_.path() / jobs).string();
    config.store_poll_s = 1;
    config.shutdown_grace_s = 1;
    auto server = Server::Start(config);
    EXPECT_TRUE(server.ok()) << server.status();
    if (!server.ok()) return nullptr;
    (*server)->WaitUntilServing();
    return *std::move(server);
  }

  static uint64_t Import(v1::Perception::Stub& stub, int classes) {
    grpc::ClientContext context;
    v1::ModelInfo info;
    auto writer = stub.ImportModel(&context, &info);
    v1::ModelChunk chunk;
    chunk.mutable_info()->set_name("shared");
    chunk.set_data(TinyPointwiseModel(classes).SerializeAsString());
    writer->Write(chunk);
    writer->WritesDone();
    const grpc::Status status = writer->Finish();
    EXPECT_TRUE(status.ok()) << status.error_message();
    return info.version();
  }

  // The latest READY version of "shared" that `stub` reports, 0 when none;
  // polls until it equals `want` (a rescan is due every second) or 30 s.
  static uint64_t WaitForVersion(v1::Perception::Stub& stub, uint64_t want) {
    uint64_t seen = 0;
    for (int i = 0; i < 300 && seen != want; ++i) {
      grpc::ClientContext context;
      v1::ModelRef ref;
      ref.set_name("shared");
      v1::ModelInfo info;
      const grpc::Status status = stub.GetModel(&context, ref, &info);
      seen = status.ok() && info.state() == v1::ModelInfo::READY ? info.version() : 0;
      if (seen != want) std::this_thread::sleep_for(100ms);
    }
    return seen;
  }

  TempDir dir_;
};

TEST_F(SharedStoreTest, VersionsCommittedThroughOneReplicaAreServedByTheOther) {
  auto a = Start("jobs-a");
  auto b = Start("jobs-b");
  ASSERT_TRUE(a && b);
  auto stub_a = cli::Connect(a->address());
  auto stub_b = cli::Connect(b->address());

  const uint64_t first = Import(*stub_a, 2);
  ASSERT_EQ(first, 1u);
  EXPECT_EQ(WaitForVersion(*stub_b, 1), 1u) << "replica b never served version 1";

  const uint64_t second = Import(*stub_b, 3);
  EXPECT_EQ(second, 2u) << "b allocates after a's version, from the shared .last_version";
  EXPECT_EQ(WaitForVersion(*stub_a, 2), 2u);

  grpc::ClientContext context;
  v1::DeleteModelRequest remove;
  remove.mutable_model()->set_name("shared");
  remove.mutable_model()->set_version(2);
  v1::DeleteModelResponse removed;
  ASSERT_TRUE(stub_a->DeleteModel(&context, remove, &removed).ok());
  EXPECT_EQ(WaitForVersion(*stub_b, 1), 1u) << "b still serves the deleted version 2";
}

TEST_F(SharedStoreTest, ConcurrentCommitsThroughTwoReplicasGetDistinctVersions) {
  auto a = Start("jobs-a");
  auto b = Start("jobs-b");
  ASSERT_TRUE(a && b);
  auto stub_a = cli::Connect(a->address());
  auto stub_b = cli::Connect(b->address());
  std::vector<uint64_t> from_a, from_b;
  std::thread ta([&] {
    for (int i = 0; i < 8; ++i) from_a.push_back(Import(*stub_a, 2));
  });
  std::thread tb([&] {
    for (int i = 0; i < 8; ++i) from_b.push_back(Import(*stub_b, 2));
  });
  ta.join();
  tb.join();
  std::set<uint64_t> all(from_a.begin(), from_a.end());
  all.insert(from_b.begin(), from_b.end());
  EXPECT_EQ(all.size(), 16u);
  EXPECT_EQ(*all.rbegin(), 16u);
  EXPECT_EQ(WaitForVersion(*stub_a, 16), 16u);
  EXPECT_EQ(WaitForVersion(*stub_b, 16), 16u);
}

TEST_F(SharedStoreTest, RoundRobinWithRetriesSeesNoFailureWhenAReplicaStops) {
  auto a = Start("jobs-a");
  auto b = Start("jobs-b");
  ASSERT_TRUE(a && b);
  {
    auto stub_a = cli::Connect(a->address());
    Import(*stub_a, 2);
  }
  auto stub_b = cli::Connect(b->address());
  ASSERT_EQ(WaitForVersion(*stub_b, 1), 1u);
  // One channel over both replicas, as clients/service_config.json sets up.
  auto channel = *cli::OpenChannel(absl::StrCat("ipv4:", a->address(), ",", b->address()), {});
  auto stub = v1::Perception::NewStub(channel);
  v1::LabelRequest request;
  request.mutable_model()->set_name("shared");
  *request.mutable_cloud()->mutable_cloud() = testing::Message(testing::TwoPlanes(1, 0.2));
  int failed = 0;
  std::string errors;
  for (int i = 0; i < 60; ++i) {
    if (i == 20) a->Shutdown();  // Replica a goes away under load.
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 30s);
    v1::LabelResponse response;
    const grpc::Status status = stub->Label(&context, request, &response);
    if (!status.ok()) {
      ++failed;
      absl::StrAppend(&errors, status.error_code(), ": ", status.error_message(), "\n");
    }
  }
  EXPECT_EQ(failed, 0) << errors;
}

TEST(ServiceConfigTest, RetriesExactlyTheIdempotentRpcs) {
  const auto config = nlohmann::json::parse(cli::ServiceConfigJson());
  EXPECT_EQ(config["loadBalancingConfig"][0].begin().key(), "round_robin");
  std::set<std::string> retried;
  for (const auto& method_config : config["methodConfig"]) {
    ASSERT_TRUE(method_config.contains("retryPolicy"));
    for (const auto& name : method_config["name"]) {
      const std::string full =
          absl::StrCat(name["service"].get<std::string>(), ".", name["method"].get<std::string>());
      if (name["service"] == "percept.v1.Perception") {
        EXPECT_NE(google::protobuf::DescriptorPool::generated_pool()->FindMethodByName(full),
                  nullptr)
            << full << " is not an RPC of the contract";
      }
      retried.insert(name["method"].get<std::string>());
    }
  }
  for (const char* unsafe :
       {"Train", "CancelJob", "DeleteModel", "ImportModel", "UploadCloud", "DeleteUpload"}) {
    EXPECT_EQ(retried.count(unsafe), 0u) << unsafe << " must not be retried";
  }
  for (const char* safe : {"Label", "GetJob", "ListModels", "GetModel", "Categorize"}) {
    EXPECT_EQ(retried.count(safe), 1u) << safe << " should be retried";
  }
}

}  // namespace
}  // namespace percept::server
