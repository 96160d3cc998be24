// The HTTP side port: /metrics scraped and parsed after real RPCs (counts by
// code, errors, the latency histogram, in-flight, queue depth, jobs and
// model versions by state, uploads), /healthz, and /readyz staying ready
// while a new model version is imported and loaded.
#include <atomic>
#include <chrono>
#include <map>
#include <string>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "clients/cli/rpc.h"
#include "core/cloud/proto_convert.h"
#include "server/server.h"
#include "tests/server/test_util.h"

// Last: a header it pulls in defines macros that break Eigen's templates.
#include <httplib.h>

namespace percept::server {
namespace {
using namespace std::chrono_literals;
using testing::TempDir;
using testing::TinyPointwiseModel;

class MetricsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    {
      ModelStore::Options options;
      options.root = dir_.path() / "store";
      auto store = *ModelStore::Open(std::move(options));
      ASSERT_TRUE(store->Commit("tiny", TinyPointwiseModel(2)).ok());
    }
    ServerConfig config;
    config.listen = "127.0.0.1:0";
    config.metrics_listen = "127.0.0.1:0";
    config.model_store = (dir_.path() / "store").string();
    config.shutdown_grace_s = 2;
    auto server = Server::Start(config);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    server_->WaitUntilServing();
    ASSERT_GT(server_->metrics_port(), 0);
    http_ = std::make_unique<httplib::Client>("127.0.0.1", server_->metrics_port());
    stub_ = cli::Connect(server_->address());
  }

  std::map<std::string, double> Scrape() {
    const auto response = http_->Get("/metrics");
    EXPECT_TRUE(response);
    if (!response) return {};
    EXPECT_EQ(response->status, 200);
    EXPECT_EQ(response->get_header_value("Content-Type").rfind("text/plain; version=0.0.4", 0), 0u);
    return testing::ParseMetrics(response->body);
  }

  int Status(const std::string& path) {
    const auto response = http_->Get(path.c_str());
    return response ? response->status : -1;
  }

  grpc::StatusCode Label(const std::string& model) {
    v1::LabelRequest request;
    request.mutable_model()->set_name(model);
    cloud::ToProto(testing::TwoPlanes(1), request.mutable_cloud()->mutable_cloud());
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 60s);
    v1::LabelResponse response;
    return stub_->Label(&context, request, &response).error_code();
  }

  TempDir dir_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<httplib::Client> http_;
  std::unique_ptr<v1::Perception::Stub> stub_;
};

TEST_F(MetricsTest, CountsRequestsByCodeWithLatencyAndState) {
  const auto before = Scrape();
  const auto count = [](const std::map<std::string, double>& m, const std::string& key) {
    const auto it = m.find(key);
    return it == m.end() ? 0.0 : it->second;
  };
  ASSERT_EQ(Label("tiny"), grpc::StatusCode::OK);
  ASSERT_EQ(Label("tiny"), grpc::StatusCode::OK);
  ASSERT_EQ(Label("nope"), grpc::StatusCode::NOT_FOUND);
  const auto after = Scrape();

  const std::string ok = "percept_requests_total{rpc=\"Label\",code=\"OK\"}";
  const std::string missing = "percept_requests_total{rpc=\"Label\",code=\"NOT_FOUND\"}";
  const std::string error = "percept_request_errors_total{rpc=\"Label\",code=\"NOT_FOUND\"}";
  EXPECT_EQ(count(after, ok) - count(before, ok), 2);
  EXPECT_EQ(count(after, missing) - count(before, missing), 1);
  EXPECT_EQ(count(after, error) - count(before, error), 1);
  EXPECT_EQ(count(after, "percept_request_errors_total{rpc=\"Label\",code=\"OK\"}"), 0);

  const std::string n = "percept_request_duration_seconds_count{rpc=\"Label\"}";
  const std::string inf = "percept_request_duration_seconds_bucket{rpc=\"Label\",le=\"+Inf\"}";
  const std::string small = "percept_request_duration_seconds_bucket{rpc=\"Label\",le=\"0.001\"}";
  EXPECT_EQ(count(after, n) - count(before, n), 3);
  EXPECT_EQ(count(after, inf), count(after, n));
  EXPECT_LE(count(after, small), count(after, inf));
  EXPECT_GT(count(after, "percept_request_duration_seconds_sum{rpc=\"Label\"}"), 0);
  EXPECT_EQ(count(after, "percept_requests_in_flight{rpc=\"Label\"}"), 0);

  EXPECT_EQ(after.at("percept_queue_depth{pool=\"compute\"}"), 0);
  EXPECT_EQ(after.at("percept_lane_queue_depth{pool=\"compute\",lane=\"Label\"}"), 0);
  EXPECT_EQ(after.at("percept_pool_busy_threads{pool=\"io\"}"), 0);
  EXPECT_EQ(after.at("percept_model_versions{state=\"READY\"}"), 1);
  EXPECT_EQ(after.at("percept_model_versions{state=\"FAILED\"}"), 0);
  EXPECT_EQ(after.at("percept_jobs{state=\"RUNNING\"}"), 0);
  EXPECT_EQ(after.at("percept_jobs{state=\"SUCCEEDED\"}"), 0);
  EXPECT_EQ(after.at("percept_uploads"), 0);
  EXPECT_EQ(after.at("percept_ready"), 1);

  v1::PointCloud cloud;
  cloud::ToProto(testing::TwoPlanes(2), &cloud);
  v1::Upload upload;
  ASSERT_TRUE(cli::UploadCloud(*stub_, cloud, &upload).ok());
  const auto uploaded = Scrape();
  EXPECT_EQ(uploaded.at("percept_uploads"), 1);
  EXPECT_EQ(uploaded.at("percept_upload_bytes"), static_cast<double>(cloud.data().size()));
  EXPECT_EQ(uploaded.at("percept_requests_total{rpc=\"UploadCloud\",code=\"OK\"}"), 1);
}

TEST_F(MetricsTest, StaysReadyWhileANewVersionLoads) {
  EXPECT_EQ(Status("/healthz"), 200);
  EXPECT_EQ(Status("/readyz"), 200);
  std::atomic<bool> done{false};
  std::atomic<int> polls{0}, unready{0};
  std::thread poller([&] {
    while (!done.load()) {
      ++polls;
      if (Status("/readyz") != 200) ++unready;
    }
  });
  for (int i = 0; i < 5; ++i) {  // Each import commits and loads a version.
    grpc::ClientContext context;
    v1::ModelInfo info;
    auto writer = stub_->ImportModel(&context, &info);
    v1::ModelChunk chunk;
    chunk.mutable_info()->set_name("tiny");
    chunk.set_data(TinyPointwiseModel(3).SerializeAsString());
    ASSERT_TRUE(writer->Write(chunk));
    writer->WritesDone();
    ASSERT_TRUE(writer->Finish().ok());
    EXPECT_EQ(info.version(), static_cast<uint64_t>(i + 2));
    EXPECT_EQ(Label("tiny"), grpc::StatusCode::OK);
  }
  done = true;
  poller.join();
  EXPECT_GT(polls.load(), 0);
  EXPECT_EQ(unready.load(), 0);
  server_->Shutdown();
  EXPECT_EQ(Status("/readyz"), -1) << "the side port closes with the server";
}

}  // namespace
}  // namespace percept::server
