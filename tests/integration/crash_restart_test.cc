// perceptd killed with SIGKILL while it trains and while it commits the
// trained model, then restarted on the same store: every committed version
// loads, no partial version is visible, the interrupted job reads FAILED
// ("interrupted by server restart"), and the models keep serving. The kill
// times sweep a whole training run (measured first without a kill), so the
// later kills land in the model write at its end.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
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

class CrashRestartTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("percept-crash");
    Restart();
    ASSERT_TRUE(server_);
    auto stub = cli::Connect(server_->address());
    grpc::ClientContext context;
    v1::ModelInfo info;
    auto writer = stub->ImportModel(&context, &info);
    v1::ModelChunk chunk;
    chunk.mutable_info()->set_name("base");
    chunk.set_data(TinyPointwiseModel(2).SerializeAsString());
    ASSERT_TRUE(writer->Write(chunk));
    writer->WritesDone();
    ASSERT_TRUE(writer->Finish().ok());
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }

  void Restart() {
    server_.reset();
    std::string error;
    server_ = Perceptd::Start(BinaryRoot() + "/bin/perceptd", dir_ + "/store", {},
                              absl::StrCat(dir_, "/perceptd-", ++starts_, ".log"), 30, &error);
    ASSERT_TRUE(server_) << error;
  }

  // Starts training "trained" on two labeled planes; returns the job id.
  std::string StartTraining() {
    v1::TrainRequest request;
    request.set_kind(v1::POINTWISE);
    request.set_model_name("trained");
    for (uint64_t seed : {1, 2}) *request.add_clouds() = Message(TwoPlanes(seed, 0.03));
    grpc::ClientContext context;
    v1::Job job;
    const grpc::Status status = cli::Connect(server_->address())->Train(&context, request, &job);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return job.id();
  }

  v1::Job GetJob(const std::string& id) {
    v1::GetJobRequest request;
    request.set_id(id);
    grpc::ClientContext context;
    v1::Job job;
    cli::Connect(server_->address())->GetJob(&context, request, &job);
    return job;
  }

  // Every version of every model, as the restarted server lists them once
  // it has finished loading them (up to 30 s).
  std::vector<v1::ModelInfo> AllVersions() {
    v1::ListModelsRequest request;
    request.set_all_versions(true);
    auto stub = cli::Connect(server_->address());
    std::vector<v1::ModelInfo> versions;
    for (auto end = Clock::now() + 30s; Clock::now() < end; std::this_thread::sleep_for(50ms)) {
      grpc::ClientContext context;
      v1::ListModelsResponse response;
      EXPECT_TRUE(stub->ListModels(&context, request, &response).ok());
      versions.assign(response.models().begin(), response.models().end());
      if (std::none_of(versions.begin(), versions.end(), [](const v1::ModelInfo& info) {
            return info.state() == v1::ModelInfo::LOADING;
          })) {
        break;
      }
    }
    return versions;
  }

  grpc::StatusCode Label(const std::string& model) {
    v1::LabelRequest request;
    request.mutable_model()->set_name(model);
    *request.mutable_cloud()->mutable_cloud() = Message(TwoPlanes(3, 0.1));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 60s);
    v1::LabelResponse response;
    return cli::Connect(server_->address())->Label(&context, request, &response).error_code();
  }

  std::string dir_;
  int starts_ = 0;
  std::unique_ptr<Perceptd> server_;
};

TEST_F(CrashRestartTest, EveryCommittedVersionLoadsAfterAKillDuringTrainingOrItsModelWrite) {
  // One training run without a kill: how long a run takes here.
  const auto started = Clock::now();
  const std::string first = StartTraining();
  while (GetJob(first).state() <= v1::Job::RUNNING && Clock::now() - started < 300s) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(GetJob(first).state(), v1::Job::SUCCEEDED) << GetJob(first).error();
  const auto run = Clock::now() - started;
  uint64_t committed = 1;  // "trained" v1.
  int interrupted = 0;

  for (double fraction : {0.1, 0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 1.0, 1.05}) {
    SCOPED_TRACE(absl::StrCat("killed at ", fraction, " of a training run"));
    const std::string id = StartTraining();
    std::this_thread::sleep_for(std::chrono::duration_cast<Clock::duration>(run * fraction));
    const bool finished = GetJob(id).state() == v1::Job::SUCCEEDED;
    ASSERT_EQ(::kill(server_->pid(), SIGKILL), 0);
    Restart();

    uint64_t newest = 0;
    for (const v1::ModelInfo& info : AllVersions()) {
      EXPECT_EQ(info.state(), v1::ModelInfo::READY)
          << info.name() << " v" << info.version() << ": " << info.error();
      if (info.name() == "trained") newest = std::max<uint64_t>(newest, info.version());
    }
    // A kill may land after the commit and before the job record says so;
    // never may a committed version go missing.
    EXPECT_GE(newest, committed + (finished ? 1 : 0));
    EXPECT_LE(newest, committed + 1);
    committed = newest;
    const v1::Job job = GetJob(id);
    if (job.state() != v1::Job::SUCCEEDED) {
      ++interrupted;
      EXPECT_EQ(job.state(), v1::Job::FAILED);
      EXPECT_EQ(job.error(), "interrupted by server restart");
    }
    EXPECT_EQ(Label("base"), grpc::StatusCode::OK);
    EXPECT_EQ(Label("trained"), grpc::StatusCode::OK);
  }
  std::printf("%d of 9 kills interrupted a training job\n", interrupted);
  EXPECT_GE(interrupted, 1) << "no kill landed while a job was running";
}

}  // namespace
}  // namespace percept::testing
