// Three perceptd processes on loopback sharing one model store (the deploy/
// compose setup without Envoy): a model imported through one replica is
// served by all three after a store rescan, and when one replica is killed
// with SIGKILL in the middle of a load test, clients on one round-robin
// channel with clients/service_config.json's retries see no failed Label.
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "clients/cli/rpc.h"
#include "tests/integration/process.h"
#include "tests/server/test_util.h"

namespace percept::testing {
namespace {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using server::testing::Message;
using server::testing::TinyPointwiseModel;
using server::testing::TwoPlanes;

std::string BinaryRoot() {
  const char* root = std::getenv("PERCEPT_BINARY_ROOT");
  return root ? root : PERCEPT_DEFAULT_BINARY_ROOT;
}

class ReplicasTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("percept-replicas");
    for (int r = 0; r < 3; ++r) {
      std::string error;
      const std::string jobs = absl::StrCat(dir_, "/jobs-", r);
      replicas_.push_back(Perceptd::Start(BinaryRoot() + "/bin/perceptd", dir_ + "/store",
                                          {"--store-poll-s", "1", "--jobs-dir", jobs},
                                          absl::StrCat(dir_, "/replica-", r, ".log"), 30, &error));
      ASSERT_TRUE(replicas_.back()) << "replica " << r << ": " << error;
    }
  }
  void TearDown() override {
    replicas_.clear();
    std::filesystem::remove_all(dir_);
  }

  // The READY version of "shared" that replica r serves, polled for up to 30 s.
  uint64_t WaitForVersion(int r, uint64_t want) {
    auto stub = cli::Connect(replicas_[r]->address());
    uint64_t seen = 0;
    for (auto end = Clock::now() + 30s; seen != want && Clock::now() < end;) {
      grpc::ClientContext context;
      v1::ModelRef ref;
      ref.set_name("shared");
      v1::ModelInfo info;
      const grpc::Status status = stub->GetModel(&context, ref, &info);
      seen = status.ok() && info.state() == v1::ModelInfo::READY ? info.version() : 0;
      if (seen != want) std::this_thread::sleep_for(100ms);
    }
    return seen;
  }

  std::string dir_;
  std::vector<std::unique_ptr<Perceptd>> replicas_;
};

TEST_F(ReplicasTest, AModelImportedThroughOneIsServedByAllAndAKilledReplicaFailsNoRequest) {
  {
    auto stub = cli::Connect(replicas_[0]->address());
    grpc::ClientContext context;
    v1::ModelInfo info;
    auto writer = stub->ImportModel(&context, &info);
    v1::ModelChunk chunk;
    chunk.mutable_info()->set_name("shared");
    chunk.set_data(TinyPointwiseModel(2).SerializeAsString());
    ASSERT_TRUE(writer->Write(chunk));
    writer->WritesDone();
    const grpc::Status status = writer->Finish();
    ASSERT_TRUE(status.ok()) << status.error_message();
    ASSERT_EQ(info.version(), 1u);
  }
  for (int r = 0; r < 3; ++r) ASSERT_EQ(WaitForVersion(r, 1), 1u) << "replica " << r;

  std::vector<std::string> addresses;
  for (const auto& r : replicas_) addresses.push_back(r->address());
  auto channel = cli::OpenChannel("ipv4:" + absl::StrJoin(addresses, ","), {});
  ASSERT_TRUE(channel.ok()) << channel.status();
  v1::LabelRequest request;
  request.mutable_model()->set_name("shared");
  *request.mutable_cloud()->mutable_cloud() = Message(TwoPlanes(1, 0.1));

  std::atomic<bool> stop{false};
  std::atomic<int> requests{0}, failed{0};
  std::mutex errors_mutex;
  std::string errors;
  std::vector<std::thread> clients;
  for (int c = 0; c < 4; ++c) {
    clients.emplace_back([&] {
      auto stub = v1::Perception::NewStub(*channel);
      while (!stop) {
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now() + 30s);
        v1::LabelResponse response;
        const grpc::Status status = stub->Label(&context, request, &response);
        ++requests;
        if (status.ok() &&
            static_cast<uint32_t>(response.labels_size()) == request.cloud().cloud().width())
          continue;
        ++failed;
        std::lock_guard<std::mutex> lock(errors_mutex);
        absl::StrAppend(&errors, status.error_code(), ": ", status.error_message(), "\n");
      }
    });
  }
  std::this_thread::sleep_for(2s);
  const int before_kill = requests;
  ASSERT_EQ(::kill(replicas_[1]->pid(), SIGKILL), 0);
  std::this_thread::sleep_for(4s);
  stop = true;
  for (auto& c : clients) c.join();

  EXPECT_GT(before_kill, 0);
  EXPECT_GT(requests - before_kill, 0) << "no request was served after the kill";
  EXPECT_EQ(failed, 0) << failed << " of " << requests << " failed:\n" << errors;
  EXPECT_EQ(WaitForVersion(0, 1), 1u);
  EXPECT_EQ(WaitForVersion(2, 1), 1u);
}

}  // namespace
}  // namespace percept::testing
