// Deadlines and client cancellation stop perception work on the server:
// a Label of a cloud that takes seconds to label is given a short deadline
// (or cancelled by the client); the server must record the call as
// DEADLINE_EXCEEDED / CANCELLED, which it does only when the work itself
// stopped early (work that ran to the end is recorded as OK), and its only
// worker must be free again for the next request.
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

class CancelTest : public ::testing::Test {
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
    config.workers = 1;
    config.shutdown_grace_s = 2;
    auto server = Server::Start(config);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    server_->WaitUntilServing();
    http_ = std::make_unique<httplib::Client>("127.0.0.1", server_->metrics_port());
    stub_ = cli::Connect(server_->address());
    // ~3.1 M points (50 MB): about ten seconds of feature computation on a
    // 2-core machine, well past the deadline below. Uploaded first, so that
    // the Label request itself is small and reaches the handler at once.
    v1::PointCloud cloud;
    cloud::ToProto(testing::TwoPlanes(1, 0.0016), &cloud);
    points_ = static_cast<int>(cloud.width() * cloud.height());
    v1::Upload upload;
    ASSERT_TRUE(cli::UploadCloud(*stub_, cloud, &upload).ok());
    big_.mutable_cloud()->set_upload_id(upload.upload_id());
    big_.mutable_model()->set_name("tiny");
    baseline_ = Scrape();
  }

  std::map<std::string, double> Scrape() {
    const auto response = http_->Get("/metrics");
    return response && response->status == 200 ? testing::ParseMetrics(response->body)
                                               : std::map<std::string, double>();
  }

  // The sample's change since SetUp (the counters are process-wide).
  double Metric(const std::string& key) {
    const auto now = Scrape();
    const auto it = now.find(key);
    const auto before = baseline_.find(key);
    return (it == now.end() ? 0.0 : it->second) -
           (before == baseline_.end() ? 0.0 : before->second);
  }

  // Polls until the server has finished `n` Label calls with `code`.
  bool WaitForLabelsFinished(const std::string& code, double n) {
    const std::string key = "percept_requests_total{rpc=\"Label\",code=\"" + code + "\"}";
    for (int i = 0; i < 600 && Metric(key) < n; ++i) std::this_thread::sleep_for(100ms);
    if (Metric(key) == n) return true;
    const auto response = http_->Get("/metrics");
    ADD_FAILURE() << (response ? response->body : "no /metrics");
    return false;
  }

  grpc::StatusCode SmallLabel() {
    v1::LabelRequest request;
    request.mutable_model()->set_name("tiny");
    cloud::ToProto(testing::TwoPlanes(2), request.mutable_cloud()->mutable_cloud());
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 60s);
    v1::LabelResponse response;
    return stub_->Label(&context, request, &response).error_code();
  }

  TempDir dir_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<httplib::Client> http_;
  std::unique_ptr<v1::Perception::Stub> stub_;
  v1::LabelRequest big_;
  int points_ = 0;
  std::map<std::string, double> baseline_;
};

TEST_F(CancelTest, ADeadlineStopsTheWorkAndFreesTheWorker) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 1500ms);
  v1::LabelResponse response;
  EXPECT_EQ(stub_->Label(&context, big_, &response).error_code(),
            grpc::StatusCode::DEADLINE_EXCEEDED);

  ASSERT_TRUE(WaitForLabelsFinished("DEADLINE_EXCEEDED", 1));
  EXPECT_EQ(Metric("percept_requests_total{rpc=\"Label\",code=\"OK\"}"), 0);
  EXPECT_EQ(Metric("percept_requests_in_flight{rpc=\"Label\"}"), 0);
  EXPECT_EQ(Metric("percept_pool_busy_threads{pool=\"compute\"}"), 0);
  EXPECT_EQ(SmallLabel(), grpc::StatusCode::OK);
}

TEST_F(CancelTest, AClientCancelStopsTheWorkAndFreesTheWorker) {
  grpc::ClientContext context;
  std::thread canceller([&] {
    const std::string in_flight = "percept_requests_in_flight{rpc=\"Label\"}";
    for (int i = 0; i < 600 && Metric(in_flight) < 1; ++i) std::this_thread::sleep_for(50ms);
    std::this_thread::sleep_for(200ms);
    context.TryCancel();
  });
  v1::LabelResponse response;
  EXPECT_EQ(stub_->Label(&context, big_, &response).error_code(), grpc::StatusCode::CANCELLED);
  canceller.join();

  ASSERT_TRUE(WaitForLabelsFinished("CANCELLED", 1));
  EXPECT_EQ(Metric("percept_requests_total{rpc=\"Label\",code=\"OK\"}"), 0);
  EXPECT_EQ(Metric("percept_pool_busy_threads{pool=\"compute\"}"), 0);
  EXPECT_EQ(SmallLabel(), grpc::StatusCode::OK);
}

// The same request without a deadline runs to the end: what the two tests
// above see is the cancellation, not a request that cannot succeed.
TEST_F(CancelTest, TheSameRequestWithoutADeadlineSucceeds) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 300s);
  v1::LabelResponse response;
  ASSERT_EQ(stub_->Label(&context, big_, &response).error_code(), grpc::StatusCode::OK);
  EXPECT_EQ(response.labels_size(), points_);
}

}  // namespace
}  // namespace percept::server
