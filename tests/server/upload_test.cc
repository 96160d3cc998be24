// Large clouds: the upload store's memory cap and time-to-live, and
// UploadCloud end to end over gRPC — a 1 M-point cloud uploaded in chunks
// and labeled by upload_id by a trained model, and every way an upload can
// be wrong getting its status.
#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "clients/cli/rpc.h"
#include "core/cloud/proto_convert.h"
#include "percept/v1/perception.grpc.pb.h"
#include "server/server.h"
#include "server/uploads/upload_store.h"
#include "tests/server/test_util.h"

namespace percept::server {
namespace {
using namespace std::chrono_literals;
using testing::Message;
using testing::TempDir;
using testing::TinyPointwiseModel;
using testing::TwoPlanes;

// n x n copies of `tile` (fields x, y first, float32) side by side, `step`
// metres apart in x and y: a large cloud whose local geometry is the tile's.
cloud::PointCloud Tiled(const cloud::PointCloud& tile, int n, float step) {
  cloud::PointCloud out = tile;
  out.width = static_cast<uint32_t>(tile.size() * n * n);
  out.row_step = out.width * out.point_step;
  out.data.resize(out.row_step);
  size_t at = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (size_t p = 0; p < tile.size(); ++p, ++at) {
        float xy[2];
        std::memcpy(xy, tile.PointData(p), sizeof(xy));
        xy[0] += static_cast<float>(i) * step;
        xy[1] += static_cast<float>(j) * step;
        std::memcpy(out.PointData(at), tile.PointData(p), tile.point_step);
        std::memcpy(out.PointData(at), xy, sizeof(xy));
      }
    }
  }
  return out;
}

TEST(UploadStoreTest, CapsMemoryAndGivesReservationsBack) {
  UploadStore store({.memory_bytes = 1000});
  auto first = store.Reserve(600);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(store.bytes_used(), 600u);
  const auto refused = store.Reserve(500);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(absl::StrContains(refused.status().message(), "--upload-memory-mb"));
  { auto dropped = *std::move(first); }  // An upload that failed gives its bytes back.
  EXPECT_EQ(store.bytes_used(), 0u);
  EXPECT_TRUE(store.Reserve(1000).ok());
  EXPECT_EQ(store.bytes_used(), 0u);
}

TEST(UploadStoreTest, HeldCloudsCountUntilDeletedOrExpired) {
  auto now = std::chrono::steady_clock::now();
  UploadStore store({.memory_bytes = 1000, .ttl = 60s, .clock = [&now] { return now; }});
  const auto a = store.Put(*store.Reserve(400), TwoPlanes(1));
  const auto b = store.Put(*store.Reserve(400), TwoPlanes(2));
  EXPECT_NE(a.id, b.id);
  EXPECT_EQ(a.id.size(), 32u);
  EXPECT_EQ(store.count(), 2);
  EXPECT_EQ(store.bytes_used(), 800u);
  EXPECT_FALSE(store.Reserve(201).ok());

  auto got = store.Get(a.id);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ((*got)->size(), TwoPlanes(1).size());
  EXPECT_TRUE(store.Delete(a.id));
  EXPECT_FALSE(store.Delete(a.id));
  EXPECT_EQ(store.Get(a.id).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store.bytes_used(), 400u);

  now += 59s;
  EXPECT_EQ(store.Sweep(), 0);
  EXPECT_TRUE(store.Get(b.id).ok());
  now += 1s;
  EXPECT_EQ(store.Get(b.id).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store.Sweep(), 1);
  EXPECT_EQ(store.count(), 0);
  EXPECT_EQ(store.bytes_used(), 0u);
  EXPECT_EQ(store.Sweep(), 0);
}

class UploadRpcTest : public ::testing::Test {
 protected:
  void Start(const std::function<void(ServerConfig&)>& configure = {}) {
    {
      ModelStore::Options options;
      options.root = dir_.path() / "store";
      auto store = *ModelStore::Open(std::move(options));
      ASSERT_TRUE(store->Commit("tiny", TinyPointwiseModel(2)).ok());
    }
    ServerConfig config;
    config.listen = "127.0.0.1:0";
    config.model_store = (dir_.path() / "store").string();
    config.shutdown_grace_s = 2;
    if (configure) configure(config);
    auto server = Server::Start(config);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    server_->WaitUntilServing();
    stub_ = cli::Connect(server_->address());
  }

  grpc::Status LabelUpload(const std::string& id, const std::string& model,
                           v1::LabelResponse* response) {
    v1::LabelRequest request;
    request.mutable_model()->set_name(model);
    request.mutable_cloud()->set_upload_id(id);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 300s);
    return stub_->Label(&context, request, response);
  }

  // Writes the chunks as given (no header filled in by a helper).
  grpc::Status UploadRaw(const std::vector<v1::CloudChunk>& chunks, v1::Upload* upload) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 60s);
    auto writer = stub_->UploadCloud(&context, upload);
    for (const auto& chunk : chunks) {
      if (!writer->Write(chunk)) break;
    }
    writer->WritesDone();
    return writer->Finish();
  }

  static v1::CloudChunk Header(const v1::PointCloud& cloud, const std::string& sha256) {
    v1::CloudChunk chunk;
    *chunk.mutable_header()->mutable_layout() = cloud;
    chunk.mutable_header()->mutable_layout()->clear_data();
    chunk.mutable_header()->set_size_bytes(cloud.data().size());
    chunk.mutable_header()->set_sha256(sha256);
    return chunk;
  }

  TempDir dir_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<v1::Perception::Stub> stub_;
};

TEST_F(UploadRpcTest, MillionPointCloudIsUploadedInChunksAndLabeledById) {
  Start([](ServerConfig& c) { c.max_message_mb = 4; });
  v1::TrainRequest train;
  train.set_kind(v1::POINTWISE);
  train.set_model_name("planes");
  (*train.mutable_parameters())["max_iterations"] = "60";
  *train.add_clouds() = Message(TwoPlanes(1));
  *train.add_clouds() = Message(TwoPlanes(2));
  v1::Job job;
  {
    grpc::ClientContext context;
    ASSERT_TRUE(stub_->Train(&context, train, &job).ok());
  }
  const cloud::PointCloud scan = Tiled(TwoPlanes(7), 36, 4);  // 36 x 36 x 800 points, 17 MB.
  ASSERT_EQ(scan.size(), 1'036'800u);
  const v1::PointCloud message = Message(scan);

  v1::LabelResponse ignored;
  v1::LabelRequest inline_request;
  inline_request.mutable_model()->set_name("tiny");
  *inline_request.mutable_cloud()->mutable_cloud() = message;
  grpc::ClientContext inline_context;
  EXPECT_EQ(stub_->Label(&inline_context, inline_request, &ignored).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED)
      << "a 17 MB unary message is over the 4 MiB limit";

  v1::Upload upload;
  ASSERT_TRUE(cli::UploadCloud(*stub_, message, &upload, 1 << 20).ok());
  EXPECT_EQ(upload.points(), scan.size());
  EXPECT_EQ(upload.size_bytes(), scan.data.size());
  EXPECT_GT(upload.expires().seconds(), 0);

  for (int i = 0; i < 600; ++i) {  // The job is tiny; wait for it to commit.
    grpc::ClientContext context;
    v1::GetJobRequest request;
    request.set_id(job.id());
    ASSERT_TRUE(stub_->GetJob(&context, request, &job).ok());
    if (job.state() != v1::Job::QUEUED && job.state() != v1::Job::RUNNING) break;
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_EQ(job.state(), v1::Job::SUCCEEDED) << job.error();

  v1::LabelResponse response;
  const grpc::Status status = LabelUpload(upload.upload_id(), "planes", &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.labels_size(), static_cast<int>(scan.size()));
  const auto truth = *cloud::ReadIntField(scan, "label");
  size_t correct = 0;
  for (size_t i = 0; i < scan.size(); ++i) correct += response.labels(i) + 1 == truth[i];
  EXPECT_GT(correct, 0.9 * scan.size());

  grpc::ClientContext context;
  v1::DeleteUploadRequest request;
  request.set_upload_id(upload.upload_id());
  v1::DeleteUploadResponse deleted;
  ASSERT_TRUE(stub_->DeleteUpload(&context, request, &deleted).ok());
  EXPECT_EQ(LabelUpload(upload.upload_id(), "planes", &response).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST_F(UploadRpcTest, BadUploadsGetExactCodes) {
  Start([](ServerConfig& c) {
    c.upload_memory_mb = 1;
    c.max_points = 5000;
  });
  const v1::PointCloud cloud = Message(TwoPlanes(1, 0.05));  // 3200 points, 51 kB.
  v1::Upload upload;
  ASSERT_TRUE(cli::UploadCloud(*stub_, cloud, &upload, 1000).ok());
  const std::string good_sha(64, '0');
  const auto code = [&](const std::vector<v1::CloudChunk>& chunks) {
    v1::Upload ignored;
    return UploadRaw(chunks, &ignored).error_code();
  };
  v1::CloudChunk data;
  data.set_data(cloud.data());

  EXPECT_EQ(code({data}), grpc::StatusCode::INVALID_ARGUMENT) << "no header";
  EXPECT_EQ(code({}), grpc::StatusCode::INVALID_ARGUMENT) << "no chunk";
  EXPECT_EQ(code({Header(cloud, good_sha), data}), grpc::StatusCode::INVALID_ARGUMENT)
      << "digest mismatch";
  EXPECT_EQ(code({Header(cloud, "xyz"), data}), grpc::StatusCode::INVALID_ARGUMENT);
  v1::CloudChunk half;
  half.set_data(cloud.data().substr(0, 100));
  EXPECT_EQ(code({Header(cloud, good_sha), half}), grpc::StatusCode::INVALID_ARGUMENT)
      << "too few bytes";
  EXPECT_EQ(code({Header(cloud, good_sha), data, half}), grpc::StatusCode::INVALID_ARGUMENT)
      << "too many bytes";
  EXPECT_EQ(code({Header(cloud, good_sha), Header(cloud, good_sha)}),
            grpc::StatusCode::INVALID_ARGUMENT)
      << "second header";

  v1::PointCloud wrong_size = cloud;
  wrong_size.set_row_step(wrong_size.row_step() + 1);
  EXPECT_EQ(code({Header(wrong_size, good_sha)}), grpc::StatusCode::INVALID_ARGUMENT);
  v1::PointCloud huge = cloud;  // 2^32 - 1 rows: refused before any memory is reserved.
  huge.set_height(0xffffffffu);
  EXPECT_EQ(code({Header(huge, good_sha)}), grpc::StatusCode::INVALID_ARGUMENT);
  v1::PointCloud overflow = cloud;  // width * point_step overflows 32 bits.
  overflow.set_width(0x40000000u);
  EXPECT_EQ(code({Header(overflow, good_sha)}), grpc::StatusCode::INVALID_ARGUMENT);
  v1::PointCloud bad_field = cloud;
  bad_field.mutable_fields(0)->set_offset(1000);
  EXPECT_EQ(code({Header(bad_field, good_sha)}), grpc::StatusCode::INVALID_ARGUMENT);
  v1::CloudChunk with_data = Header(cloud, good_sha);
  with_data.mutable_header()->mutable_layout()->set_data("x");
  EXPECT_EQ(code({with_data}), grpc::StatusCode::INVALID_ARGUMENT);

  const v1::PointCloud big = Message(TwoPlanes(1, 0.044));      // 4050 points: under max_points.
  const v1::PointCloud over_cap = Message(TwoPlanes(1, 0.03));  // 8978 points: over max_points.
  EXPECT_EQ(cli::UploadCloud(*stub_, over_cap, &upload).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::PointCloud wide = big;  // Padding makes it 1.5 MiB: over the 1 MiB upload memory.
  wide.set_point_step(static_cast<uint32_t>((1 << 20) * 3 / 2 / wide.width()));
  wide.set_row_step(wide.point_step() * wide.width());
  wide.set_data(std::string(wide.row_step(), '\0'));
  EXPECT_EQ(cli::UploadCloud(*stub_, wide, &upload).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);

  v1::LabelResponse response;
  EXPECT_EQ(LabelUpload("0123456789abcdef0123456789abcdef", "tiny", &response).error_code(),
            grpc::StatusCode::NOT_FOUND);
  grpc::ClientContext context;
  v1::DeleteUploadRequest request;
  v1::DeleteUploadResponse deleted;
  EXPECT_EQ(stub_->DeleteUpload(&context, request, &deleted).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(UploadRpcTest, PointLimitAppliesToInlineClouds) {
  Start([](ServerConfig& c) { c.max_points = 1000; });
  v1::LabelRequest request;
  request.mutable_model()->set_name("tiny");
  *request.mutable_cloud()->mutable_cloud() = Message(TwoPlanes(1, 0.05));  // 3200 points.
  grpc::ClientContext context;
  v1::LabelResponse response;
  const grpc::Status status = stub_->Label(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(absl::StrContains(status.error_message(), "--max-points")) << status.error_message();
}

}  // namespace
}  // namespace percept::server
