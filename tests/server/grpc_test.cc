// The whole service in-process over gRPC on 127.0.0.1:0: health, a real
// train -> watch -> label round trip, export/import, and bad input for every
// RPC with the exact status code it must get.
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <thread>

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "core/cloud/io.h"
#include "core/cloud/proto_convert.h"
#include "core/rgbd/datasets.h"
#include "core/sim/simulate.h"
#include "percept/v1/perception.grpc.pb.h"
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

class GrpcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(data_);
    ASSERT_TRUE(cloud::WritePcd(TwoPlanes(1), (data_ / "planes.pcd").string()).ok());
    testing::WriteFile(dir_.path() / "secret.pcd", "outside");
    fs::create_symlink(dir_.path() / "secret.pcd", data_ / "link.pcd");
    {
      ModelStore::Options options;
      options.root = store_;
      auto store = *ModelStore::Open(std::move(options));
      ASSERT_TRUE(store->Commit("tiny", TinyPointwiseModel(2)).ok());
    }
    testing::WriteFile(store_ / "broken" / "1" / "model.pb", "garbage");
    StartServer();
  }

  void StartServer(const std::function<void(ServerConfig&)>& configure = {}) {
    ServerConfig config;
    config.listen = "127.0.0.1:0";
    config.model_store = store_.string();
    config.data_roots = {data_.string()};
    config.max_model_mb = 1;
    config.shutdown_grace_s = 2;
    if (configure) configure(config);
    auto server = Server::Start(config);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    server_->WaitUntilServing();
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    stub_ = v1::Perception::NewStub(channel_);
  }

  std::unique_ptr<grpc::ClientContext> Context() {
    auto context = std::make_unique<grpc::ClientContext>();
    context->set_deadline(std::chrono::system_clock::now() + 60s);
    return context;
  }

  grpc::Status Label(const v1::LabelRequest& request, v1::LabelResponse* response = nullptr) {
    v1::LabelResponse ignored;
    return stub_->Label(Context().get(), request, response ? response : &ignored);
  }

  v1::LabelRequest LabelInline(const v1::PointCloud& cloud, const std::string& model = "tiny") {
    v1::LabelRequest request;
    request.mutable_model()->set_name(model);
    *request.mutable_cloud()->mutable_cloud() = cloud;
    return request;
  }

  v1::LabelRequest LabelPath(const std::string& path) {
    v1::LabelRequest request;
    request.mutable_model()->set_name("tiny");
    request.mutable_cloud()->set_server_path(path);
    return request;
  }

  v1::TrainRequest TrainPlanes() {
    v1::TrainRequest request;
    request.set_kind(v1::POINTWISE);
    request.set_model_name("planes");
    (*request.mutable_parameters())["max_iterations"] = "60";
    *request.add_clouds() = Message(TwoPlanes(1));
    *request.add_clouds() = Message(TwoPlanes(2));
    request.set_validation_fraction(0.5);
    return request;
  }

  grpc::StatusCode TrainCode(const v1::TrainRequest& request) {
    v1::Job job;
    return stub_->Train(Context().get(), request, &job).error_code();
  }

  // grpc.health.v1.Health/Check, encoded by hand: field 1 (service) in the
  // request, field 1 (status) in the response.
  int HealthStatus(const std::string& service) {
    grpc::GenericStub generic(channel_);
    std::string bytes;
    if (!service.empty()) bytes = std::string("\x0a") + static_cast<char>(service.size()) + service;
    grpc::Slice slice(bytes);
    grpc::ByteBuffer request(&slice, 1), response;
    grpc::ClientContext context;
    std::promise<grpc::Status> done;
    generic.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request,
                      &response, [&](grpc::Status status) { done.set_value(status); });
    if (!done.get_future().get().ok()) return -1;
    std::vector<grpc::Slice> slices;
    response.Dump(&slices);
    std::string out;
    for (const auto& s : slices) out.append(reinterpret_cast<const char*>(s.begin()), s.size());
    return out.size() == 2 && out[0] == 0x08 ? out[1] : 0;
  }

  // grpc.reflection.v1alpha list_services (request field 7), by hand: the
  // raw response bytes, which name every service.
  std::string ReflectionListServices() {
    grpc::GenericStub generic(channel_);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 10s);
    grpc::CompletionQueue cq;
    const auto step = [&cq](int expected) {
      void* tag = nullptr;
      bool ok = false;
      return cq.Next(&tag, &ok) && ok && tag == reinterpret_cast<void*>(expected);
    };
    auto call = generic.PrepareCall(
        &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
    call->StartCall(reinterpret_cast<void*>(1));
    if (!step(1)) return "";
    grpc::Slice slice(std::string("\x3a\x00", 2));
    grpc::ByteBuffer request(&slice, 1), response;
    call->Write(request, reinterpret_cast<void*>(2));
    if (!step(2)) return "";
    call->Read(&response, reinterpret_cast<void*>(3));
    const bool read = step(3);
    call->WritesDone(reinterpret_cast<void*>(4));
    step(4);
    grpc::Status status;
    call->Finish(&status, reinterpret_cast<void*>(5));
    step(5);
    cq.Shutdown();
    void* tag;
    bool ok;
    while (cq.Next(&tag, &ok)) {
    }
    if (!read) return "";
    std::vector<grpc::Slice> slices;
    response.Dump(&slices);
    std::string out;
    for (const auto& s : slices) out.append(reinterpret_cast<const char*>(s.begin()), s.size());
    return out;
  }

  v1::Job WaitForJob(const std::string& id) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 120s);
    v1::GetJobRequest request;
    request.set_id(id);
    auto reader = stub_->WatchJob(&context, request);
    v1::Job job, last;
    while (reader->Read(&job)) {
      EXPECT_GE(job.fraction(), last.fraction());
      last = job;
    }
    EXPECT_TRUE(reader->Finish().ok());
    return last;
  }

  TempDir dir_;
  fs::path data_ = dir_.path() / "data";
  fs::path store_ = dir_.path() / "store";
  std::unique_ptr<Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Perception::Stub> stub_;
};

TEST_F(GrpcTest, ReportsServingAndListsTheStore) {
  EXPECT_TRUE(absl::StartsWith(server_->address(), "127.0.0.1:"));
  EXPECT_GT(server_->port(), 0);
  EXPECT_EQ(HealthStatus(""), 1);
  EXPECT_EQ(HealthStatus("percept.v1.Perception"), 1);
  const std::string services = ReflectionListServices();
  EXPECT_TRUE(absl::StrContains(services, "percept.v1.Perception")) << services;
  EXPECT_TRUE(absl::StrContains(services, "grpc.health.v1.Health")) << services;

  v1::ListModelsRequest request;
  request.set_all_versions(true);
  v1::ListModelsResponse response;
  ASSERT_TRUE(stub_->ListModels(Context().get(), request, &response).ok());
  ASSERT_EQ(response.models_size(), 2);
  EXPECT_EQ(response.models(0).name(), "broken");
  EXPECT_EQ(response.models(0).state(), v1::ModelInfo::FAILED);
  EXPECT_FALSE(response.models(0).error().empty());
  EXPECT_EQ(response.models(1).name(), "tiny");
  EXPECT_EQ(response.models(1).state(), v1::ModelInfo::READY);

  v1::ModelRef ref;
  ref.set_name("broken:1");
  v1::ModelInfo info;
  ASSERT_TRUE(stub_->GetModel(Context().get(), ref, &info).ok());
  EXPECT_EQ(info.state(), v1::ModelInfo::FAILED);

  server_->Shutdown();
  EXPECT_EQ(HealthStatus(""), -1);
}

TEST_F(GrpcTest, TrainWatchAndLabelEndToEnd) {
  v1::Job job;
  ASSERT_TRUE(stub_->Train(Context().get(), TrainPlanes(), &job).ok());
  EXPECT_EQ(job.state(), v1::Job::QUEUED);
  EXPECT_FALSE(job.id().empty());
  const v1::Job done = WaitForJob(job.id());
  ASSERT_EQ(done.state(), v1::Job::SUCCEEDED) << done.error();
  EXPECT_EQ(done.model_version(), 1u);
  EXPECT_GT(done.metrics().at("overall_accuracy"), 0.9);

  v1::ListJobsResponse jobs;
  ASSERT_TRUE(stub_->ListJobs(Context().get(), {}, &jobs).ok());
  ASSERT_EQ(jobs.jobs_size(), 1);
  EXPECT_EQ(jobs.jobs(0).state(), v1::Job::SUCCEEDED);

  const cloud::PointCloud scan = TwoPlanes(5);
  v1::LabelResponse response;
  ASSERT_TRUE(Label(LabelInline(Message(scan), "planes"), &response).ok());
  EXPECT_EQ(response.model().name(), "planes");
  EXPECT_EQ(response.model().version(), 1u);
  EXPECT_EQ(std::vector<std::string>(response.class_names().begin(), response.class_names().end()),
            (std::vector<std::string>{"1", "2"}));
  ASSERT_EQ(response.labels_size(), static_cast<int>(scan.size()));
  ASSERT_EQ(response.confidence_size(), static_cast<int>(scan.size()));
  const auto truth = *cloud::ReadIntField(scan, "label");
  int correct = 0;
  for (size_t i = 0; i < scan.size(); ++i) correct += response.labels(i) + 1 == truth[i];
  EXPECT_GT(correct, 0.9 * scan.size());
  EXPECT_TRUE(response.timing().seconds().contains("label"));
  EXPECT_TRUE(response.timing().seconds().contains("total"));

  v1::LabelResponse by_path;
  auto request = LabelPath("planes.pcd");
  request.mutable_model()->set_name("planes:1");
  ASSERT_TRUE(Label(request, &by_path).ok());
  EXPECT_EQ(by_path.labels_size(), static_cast<int>(TwoPlanes(1).size()));
}

// A training request that keeps the job busy until it is cancelled.
v1::TrainRequest SlowTraining() {
  v1::TrainRequest request;
  request.set_kind(v1::POINTWISE);
  request.set_model_name("slow");
  (*request.mutable_parameters())["max_iterations"] = "100000";
  for (int i = 0; i < 4; ++i) *request.add_clouds() = Message(TwoPlanes(i, 0.03));
  return request;
}

TEST_F(GrpcTest, CancelRunningJobCommitsNothing) {
  v1::Job job;
  ASSERT_TRUE(stub_->Train(Context().get(), SlowTraining(), &job).ok());
  v1::GetJobRequest id;
  id.set_id(job.id());
  v1::Job current;
  for (int i = 0; i < 20000 && current.state() != v1::Job::RUNNING; ++i) {
    ASSERT_TRUE(stub_->GetJob(Context().get(), id, &current).ok());
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_EQ(current.state(), v1::Job::RUNNING);
  v1::Job cancelled;
  ASSERT_TRUE(stub_->CancelJob(Context().get(), id, &cancelled).ok());
  const v1::Job done = WaitForJob(job.id());
  EXPECT_EQ(done.state(), v1::Job::CANCELLED);
  EXPECT_EQ(done.error(), "cancelled by request");
  EXPECT_EQ(done.model_version(), 0u);
  v1::ModelRef ref;
  ref.set_name("slow");
  v1::ModelInfo info;
  EXPECT_EQ(stub_->GetModel(Context().get(), ref, &info).error_code(), grpc::NOT_FOUND);
}

TEST_F(GrpcTest, ShutdownCancelsJobsEndsWatchersAndRestartKeepsTheRecords) {
  v1::Job job;
  ASSERT_TRUE(stub_->Train(Context().get(), SlowTraining(), &job).ok());
  grpc::ClientContext watch_context;
  v1::GetJobRequest id;
  id.set_id(job.id());
  auto watch = stub_->WatchJob(&watch_context, id);
  v1::Job seen;
  ASSERT_TRUE(watch->Read(&seen));
  server_->Shutdown();
  v1::Job last = seen;
  while (watch->Read(&seen)) last = seen;
  EXPECT_EQ(last.state(), v1::Job::CANCELLED);
  EXPECT_EQ(last.error(), "server shutting down");

  StartServer();
  v1::Job after;
  ASSERT_TRUE(stub_->GetJob(Context().get(), id, &after).ok());
  EXPECT_EQ(after.state(), v1::Job::CANCELLED);
  v1::ListModelsResponse models;
  ASSERT_TRUE(stub_->ListModels(Context().get(), {}, &models).ok());
  EXPECT_EQ(models.models_size(), 2);  // tiny and broken, no "slow".
}

TEST_F(GrpcTest, FullComputeQueueIsResourceExhaustedAtOnce) {
  server_.reset();
  StartServer([](ServerConfig& config) {
    config.workers = 1;
    config.max_queued_requests = 0;
  });
  const v1::LabelRequest request = LabelInline(Message(TwoPlanes(1, 0.005)));
  constexpr int kCalls = 4;
  std::vector<grpc::ClientContext> contexts(kCalls);
  std::vector<v1::LabelResponse> responses(kCalls);
  std::vector<grpc::Status> statuses(kCalls);
  std::vector<std::promise<void>> done(kCalls);
  for (int i = 0; i < kCalls; ++i) {
    stub_->async()->Label(&contexts[i], &request, &responses[i], [&, i](grpc::Status status) {
      statuses[i] = status;
      done[i].set_value();
    });
  }
  int ok = 0, exhausted = 0;
  for (int i = 0; i < kCalls; ++i) {
    done[i].get_future().wait();
    ok += statuses[i].ok();
    exhausted += statuses[i].error_code() == grpc::RESOURCE_EXHAUSTED;
  }
  EXPECT_GE(ok, 1);
  EXPECT_GE(exhausted, 1);
  EXPECT_EQ(ok + exhausted, kCalls);
}

TEST_F(GrpcTest, LabelRejectsBadInputWithExactCodes) {
  const v1::PointCloud good = Message(TwoPlanes(1, 0.2));
  ASSERT_TRUE(Label(LabelInline(good)).ok());

  v1::PointCloud empty = good;
  empty.set_width(0);
  empty.set_row_step(0);
  empty.clear_data();
  cloud::PointCloud nan_cloud = TwoPlanes(1, 0.2);
  testing::MakeAllNaN(nan_cloud);
  v1::PointCloud step = good;
  step.set_point_step(8);  // Smaller than the fields (z ends at 12, label at 16).
  v1::PointCloud truncated = good;
  truncated.mutable_data()->resize(good.data().size() - 3);
  v1::PointCloud row_step = good;
  row_step.set_row_step(good.row_step() - 16);
  v1::PointCloud big_endian = good;
  big_endian.set_is_bigendian(true);
  v1::PointCloud overflow = good;
  overflow.set_width(std::numeric_limits<uint32_t>::max());
  overflow.set_height(std::numeric_limits<uint32_t>::max());
  v1::PointCloud no_xyz =
      Message(*cloud::WithField(cloud::MakeCloud(10, 1, {{"intensity", cloud::DataType::kFloat32}}),
                                "label", cloud::DataType::kInt32, std::vector<double>(10, 1)));

  const std::pair<v1::LabelRequest, grpc::StatusCode> cases[] = {
      {LabelInline(empty), grpc::INVALID_ARGUMENT},
      {LabelInline(Message(nan_cloud)), grpc::INVALID_ARGUMENT},
      {LabelInline(step), grpc::INVALID_ARGUMENT},
      {LabelInline(truncated), grpc::INVALID_ARGUMENT},
      {LabelInline(row_step), grpc::INVALID_ARGUMENT},
      {LabelInline(big_endian), grpc::INVALID_ARGUMENT},
      {LabelInline(overflow), grpc::INVALID_ARGUMENT},
      {LabelInline(no_xyz), grpc::INVALID_ARGUMENT},
      {LabelInline(good, "nosuchmodel"), grpc::NOT_FOUND},
      {LabelInline(good, "tiny:9"), grpc::NOT_FOUND},
      {LabelInline(good, "broken"), grpc::FAILED_PRECONDITION},
      {LabelInline(good, ""), grpc::INVALID_ARGUMENT},
      {LabelInline(good, "../tiny"), grpc::INVALID_ARGUMENT},
      {LabelInline(good, "tiny:zero"), grpc::INVALID_ARGUMENT},
      {LabelPath("../secret.pcd"), grpc::PERMISSION_DENIED},
      {LabelPath((dir_.path() / "secret.pcd").string()), grpc::PERMISSION_DENIED},
      {LabelPath("link.pcd"), grpc::PERMISSION_DENIED},
      {LabelPath("/etc/passwd"), grpc::PERMISSION_DENIED},
      {LabelPath("missing.pcd"), grpc::NOT_FOUND},
  };
  for (const auto& [request, code] : cases) {
    const grpc::Status status = Label(request);
    EXPECT_EQ(status.error_code(), code)
        << request.ShortDebugString().substr(0, 300) << " -> " << status.error_message();
    EXPECT_FALSE(status.error_message().empty());
  }

  v1::LabelRequest no_source;
  no_source.mutable_model()->set_name("tiny");
  EXPECT_EQ(Label(no_source).error_code(), grpc::INVALID_ARGUMENT);
  v1::LabelRequest upload = no_source;
  upload.mutable_cloud()->set_upload_id("u1");
  EXPECT_EQ(Label(upload).error_code(), grpc::NOT_FOUND) << "an unknown upload";
  v1::LabelRequest option = LabelInline(good);
  (*option.mutable_options())["iterations"] = "3";
  EXPECT_EQ(Label(option).error_code(), grpc::INVALID_ARGUMENT);
  v1::LabelRequest images = LabelInline(good);
  images.add_images();
  EXPECT_EQ(Label(images).error_code(), grpc::INVALID_ARGUMENT);

  const grpc::Status step_status = Label(LabelInline(step));
  EXPECT_TRUE(absl::StrContains(step_status.error_message(), "point_step"))
      << step_status.error_message();
  const grpc::Status nan_status = Label(LabelInline(Message(nan_cloud)));
  EXPECT_TRUE(absl::StrContains(nan_status.error_message(), "finite"))
      << nan_status.error_message();
}

// A simulated room frame as the two images of a LabelRequest: bgr8 colour
// and 16UC1 depth in millimetres with the intrinsics and the camera pose.
v1::LabelRequest RoomImages(const rgbd::Frame& f, const std::string& model) {
  v1::LabelRequest request;
  request.mutable_model()->set_name(model);
  v1::Image* color = request.add_images();
  color->set_role(v1::Image::COLOR);
  color->set_width(static_cast<uint32_t>(f.width()));
  color->set_height(static_cast<uint32_t>(f.height()));
  color->set_encoding("bgr8");
  color->set_data(std::string(reinterpret_cast<const char*>(f.color.data), f.color.total() * 3));
  v1::Image* depth = request.add_images();
  depth->set_role(v1::Image::DEPTH);
  depth->set_width(color->width());
  depth->set_height(color->height());
  depth->set_encoding("16UC1");
  std::string mm(f.color.total() * 2, '\0');
  for (int v = 0; v < f.height(); ++v) {
    for (int u = 0; u < f.width(); ++u) {
      const float z = f.points.at<cv::Vec3f>(v, u)[2];
      const uint16_t d =
          std::isfinite(z) && z > 0 ? static_cast<uint16_t>(std::lround(z * 1000)) : 0;
      std::memcpy(&mm[(static_cast<size_t>(v) * f.width() + u) * 2], &d, 2);
    }
  }
  depth->set_data(mm);
  auto* k = depth->mutable_intrinsics();
  k->set_fx(f.intrinsics.fx), k->set_fy(f.intrinsics.fy);
  k->set_cx(f.intrinsics.cx), k->set_cy(f.intrinsics.cy);
  cloud::ToProto(f.camera_to_world, depth->mutable_camera_in_cloud());
  return request;
}

TEST_F(GrpcTest, LabelTakesColourAndDepthImagesWithIntrinsics) {
  const auto room = rgbd::SimRoomFrame(940001);
  ASSERT_TRUE(room.ok()) << room.status();
  v1::TrainRequest train;
  train.set_kind(v1::GEOMETRIC);
  train.set_model_name("geo");
  // Train needs a cloud; the baseline learns nothing from it.
  const std::vector<double> truth(room->truth.begin(), room->truth.end());
  auto labeled =
      cloud::WithField(rgbd::FrameToCloud(room->frame), "label", cloud::DataType::kInt32, truth);
  ASSERT_TRUE(labeled.ok()) << labeled.status();
  *train.add_clouds() = Message(*labeled);
  v1::Job job;
  const grpc::Status trained = stub_->Train(Context().get(), train, &job);
  ASSERT_TRUE(trained.ok()) << trained.error_message();
  const v1::Job done = WaitForJob(job.id());
  ASSERT_EQ(done.state(), v1::Job::SUCCEEDED) << done.error();
  v1::LabelResponse response;
  const grpc::Status ok = Label(RoomImages(room->frame, "geo"), &response);
  ASSERT_TRUE(ok.ok()) << ok.error_message();
  ASSERT_EQ(response.labels_size(), room->frame.width() * room->frame.height());
  size_t right = 0, scored = 0;
  for (size_t i = 0; i < room->truth.size(); ++i) {
    if (room->truth[i] < 0) continue;
    ++scored;
    right += response.labels(static_cast<int>(i)) == room->truth[i];
  }
  EXPECT_GT(static_cast<double>(right) / scored, 0.9);
  EXPECT_GT(response.segments_size(), 2);

  // Each malformed request is INVALID_ARGUMENT with the reason named.
  const v1::LabelRequest good = RoomImages(room->frame, "geo");
  auto expect = [&](v1::LabelRequest request, const std::string& reason) {
    const grpc::Status status = Label(request);
    EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT) << reason;
    EXPECT_TRUE(absl::StrContains(status.error_message(), reason)) << status.error_message();
  };
  v1::LabelRequest r = good;
  r.mutable_images(0)->set_encoding("yuv422");
  expect(r, "encoding");
  r = good;
  r.mutable_images(1)->set_encoding("mono8");
  expect(r, "no depth encoding");
  r = good;
  r.mutable_images(1)->set_width(r.images(1).width() / 2);
  r.mutable_images(1)->mutable_intrinsics()->set_cx(100);
  expect(r, "differ in size");
  r = good;
  r.mutable_images(1)->mutable_data()->resize(100);
  expect(r, "bytes for");
  r = good;
  r.mutable_images()->RemoveLast();
  expect(r, "one COLOR and one DEPTH");
  r = good;
  r.mutable_images(1)->set_data(std::string(r.images(1).data().size(), '\0'));
  expect(r, "no depth");
  r = good;
  r.mutable_images(1)->mutable_intrinsics()->set_width(10);
  r.mutable_images(1)->mutable_intrinsics()->set_height(10);
  expect(r, "intrinsics");
  r = good;
  *r.mutable_cloud()->mutable_cloud() = Message(TwoPlanes(1));
  expect(r, "not both");
  r = good;
  r.mutable_model()->set_name("tiny");
  expect(r, "takes no images");
}

TEST_F(GrpcTest, PartlyNaNCloudGetsMinusOneWhereInvalid) {
  cloud::PointCloud scan = TwoPlanes(1, 0.2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(scan.PointData(3), &nan, sizeof(float));
  v1::LabelResponse response;
  ASSERT_TRUE(Label(LabelInline(Message(scan)), &response).ok());
  ASSERT_EQ(response.labels_size(), static_cast<int>(scan.size()));
  EXPECT_EQ(response.labels(3), -1);
  EXPECT_EQ(response.labels(4), 0);
}

TEST_F(GrpcTest, TrainRejectsBadInputWithExactCodes) {
  v1::TrainRequest good = TrainPlanes();
  auto with = [&](auto edit) {
    v1::TrainRequest request = good;
    edit(request);
    return TrainCode(request);
  };
  EXPECT_EQ(with([](auto& r) { r.set_kind(v1::MODEL_KIND_UNSPECIFIED); }), grpc::INVALID_ARGUMENT);
  // RGBD_MRF is implemented; the pointwise parameter max_iterations is not one of its options.
  EXPECT_EQ(with([](auto& r) { r.set_kind(v1::RGBD_MRF); }), grpc::INVALID_ARGUMENT);
  // CASCADE is implemented; max_iterations is not one of its keys either.
  EXPECT_EQ(with([](auto& r) { r.set_kind(v1::CASCADE); }), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(with([](auto& r) { r.set_model_name("a/b"); }), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(with([](auto& r) { r.set_model_name(std::string(65, 'a')); }), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(with([](auto& r) { (*r.mutable_parameters())["nope"] = "1"; }), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(with([](auto& r) { r.set_validation_fraction(1.5); }), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(with([](auto& r) { r.clear_clouds(); }), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(with([](auto& r) { r.mutable_clouds(0)->set_point_step(4); }), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(with([](auto& r) { r.mutable_clouds(0)->mutable_data()->resize(7); }),
            grpc::INVALID_ARGUMENT);
  EXPECT_EQ(with([](auto& r) { r.add_data_paths("../secret.pcd"); }), grpc::PERMISSION_DENIED);
  EXPECT_EQ(with([](auto& r) { r.add_data_paths("link.pcd"); }), grpc::PERMISSION_DENIED);
  EXPECT_EQ(with([](auto& r) { r.add_data_paths("nothing.pcd"); }), grpc::NOT_FOUND);
  EXPECT_EQ(with([](auto& r) { r.set_label_map_path("/etc/hosts"); }), grpc::PERMISSION_DENIED);

  v1::ListJobsResponse jobs;
  ASSERT_TRUE(stub_->ListJobs(Context().get(), {}, &jobs).ok());
  EXPECT_EQ(jobs.jobs_size(), 0);  // Nothing bad was queued.
}

TEST_F(GrpcTest, JobAndModelRpcsRejectBadInput) {
  v1::GetJobRequest job;
  job.set_id("job-unknown");
  v1::Job out;
  EXPECT_EQ(stub_->GetJob(Context().get(), job, &out).error_code(), grpc::NOT_FOUND);
  EXPECT_EQ(stub_->CancelJob(Context().get(), job, &out).error_code(), grpc::NOT_FOUND);
  auto context = Context();
  auto watch = stub_->WatchJob(context.get(), job);
  EXPECT_FALSE(watch->Read(&out));
  EXPECT_EQ(watch->Finish().error_code(), grpc::NOT_FOUND);

  v1::ModelRef ref;
  v1::ModelInfo info;
  for (const auto& [name, code] :
       std::vector<std::pair<std::string, grpc::StatusCode>>{{"nosuch", grpc::NOT_FOUND},
                                                             {"tiny:4", grpc::NOT_FOUND},
                                                             {"", grpc::INVALID_ARGUMENT},
                                                             {"..", grpc::INVALID_ARGUMENT},
                                                             {"tiny:0", grpc::INVALID_ARGUMENT}}) {
    ref.set_name(name);
    EXPECT_EQ(stub_->GetModel(Context().get(), ref, &info).error_code(), code) << name;
    v1::DeleteModelRequest del;
    *del.mutable_model() = ref;
    v1::DeleteModelResponse deleted;
    EXPECT_EQ(stub_->DeleteModel(Context().get(), del, &deleted).error_code(), code) << name;
    auto export_context = Context();
    auto reader = stub_->ExportModel(export_context.get(), ref);
    v1::ModelChunk chunk;
    while (reader->Read(&chunk)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), code) << name;
  }
  ref.set_name("broken");
  auto export_context = Context();
  auto reader = stub_->ExportModel(export_context.get(), ref);
  v1::ModelChunk chunk;
  while (reader->Read(&chunk)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::FAILED_PRECONDITION);
}

TEST_F(GrpcTest, PerceptionMethodsCheckModelAndCloud) {
  const v1::PointCloud good = Message(TwoPlanes(1, 0.2));
  v1::PointCloud truncated = good;
  truncated.mutable_data()->resize(10);
  v1::CategorizeResponse categorized;
  v1::CategorizeRequest categorize;
  categorize.mutable_model()->set_name("tabletop");
  *categorize.mutable_cloud()->mutable_cloud() = good;
  // Categorize is implemented (categorize.cc): an unknown model is NOT_FOUND.
  grpc::Status status = stub_->Categorize(Context().get(), categorize, &categorized);
  EXPECT_EQ(status.error_code(), grpc::NOT_FOUND);
  categorize.mutable_model()->set_name("tiny");
  status = stub_->Categorize(Context().get(), categorize, &categorized);
  EXPECT_EQ(status.error_code(), grpc::FAILED_PRECONDITION);  // Wrong kind.
  EXPECT_TRUE(absl::StrContains(status.error_message(), "POINTWISE")) << status.error_message();
  categorize.mutable_model()->set_name("bad name");
  EXPECT_EQ(stub_->Categorize(Context().get(), categorize, &categorized).error_code(),
            grpc::INVALID_ARGUMENT);

  v1::LocalizeRequest localize;
  v1::LocalizeResponse localized;
  // Localize is implemented (localize.cc): an unknown model is NOT_FOUND,
  // one of another kind FAILED_PRECONDITION (LocalizeTrainsACascade...
  // covers the rest).
  localize.mutable_model()->set_name("objects");
  localize.mutable_cloud()->set_server_path("planes.pcd");
  status = stub_->Localize(Context().get(), localize, &localized);
  EXPECT_EQ(status.error_code(), grpc::NOT_FOUND);
  localize.mutable_model()->set_name("tiny");
  status = stub_->Localize(Context().get(), localize, &localized);
  EXPECT_EQ(status.error_code(), grpc::FAILED_PRECONDITION);
  EXPECT_EQ(status.error_message(),
            "Localize: model 'tiny:1' is of kind POINTWISE; Localize needs a CASCADE model");
  localize.mutable_model()->set_name("bad name");
  EXPECT_EQ(stub_->Localize(Context().get(), localize, &localized).error_code(),
            grpc::INVALID_ARGUMENT);

  v1::CompleteOcclusionsRequest complete;
  v1::CompleteOcclusionsResponse completed;
  *complete.mutable_cloud()->mutable_cloud() = good;
  EXPECT_EQ(stub_->CompleteOcclusions(Context().get(), complete, &completed).error_code(),
            grpc::INVALID_ARGUMENT);           // Neither model nor labels.
  complete.mutable_model()->set_name("tiny");  // It labels the cloud, then completion runs.
  status = stub_->CompleteOcclusions(Context().get(), complete, &completed);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(completed.class_names_size(), completed.model().class_names_size());
  complete.add_labels(0);
  EXPECT_EQ(stub_->CompleteOcclusions(Context().get(), complete, &completed).error_code(),
            grpc::INVALID_ARGUMENT);  // Both a model and labels.
  complete.clear_labels();
  (*complete.mutable_options())["classes"] = "nosuch";
  status = stub_->CompleteOcclusions(Context().get(), complete, &completed);
  EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_TRUE(absl::StrContains(status.error_message(), "nosuch")) << status.error_message();
  complete.clear_options();
  complete.clear_model();
  complete.add_labels(1);
  EXPECT_EQ(stub_->CompleteOcclusions(Context().get(), complete, &completed).error_code(),
            grpc::INVALID_ARGUMENT);  // One label for many points.
  cloud::PointCloud nan_cloud = TwoPlanes(1, 0.2);
  testing::MakeAllNaN(nan_cloud);
  *complete.mutable_cloud()->mutable_cloud() = Message(nan_cloud);
  EXPECT_EQ(stub_->CompleteOcclusions(Context().get(), complete, &completed).error_code(),
            grpc::INVALID_ARGUMENT);
}

TEST_F(GrpcTest, ExportImportRoundTripInChunks) {
  {  // A model larger than one chunk: many classes.
    ModelStore::Options options;
    server_.reset();
    options.root = store_;
    auto store = *ModelStore::Open(std::move(options));
    ASSERT_TRUE(store->Commit("wide", TinyPointwiseModel(6000)).ok());
  }
  StartServer([](ServerConfig& config) { config.max_model_mb = 4; });
  v1::ModelRef ref;
  ref.set_name("wide");
  auto context = Context();
  auto reader = stub_->ExportModel(context.get(), ref);
  std::vector<v1::ModelChunk> chunks;
  v1::ModelChunk chunk;
  std::string bytes;
  while (reader->Read(&chunk)) {
    EXPECT_LE(chunk.data().size(), 1u << 20);
    bytes += chunk.data();
    chunks.push_back(chunk);
  }
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_GE(chunks.size(), 2u);
  EXPECT_EQ(chunks[0].info().name(), "wide");
  EXPECT_FALSE(chunks[1].has_info());
  v1::Model model;
  ASSERT_TRUE(model.ParseFromString(bytes));
  EXPECT_EQ(model.info().class_names_size(), 6000);

  const auto import = [&](const std::string& name, const std::string& data, v1::ModelInfo* info) {
    auto import_context = Context();
    auto writer = stub_->ImportModel(import_context.get(), info);
    for (size_t offset = 0; offset < data.size() || offset == 0; offset += 1 << 20) {
      v1::ModelChunk part;
      if (offset == 0) part.mutable_info()->set_name(name);
      part.set_data(data.substr(offset, 1 << 20));
      if (!writer->Write(part)) break;
    }
    writer->WritesDone();
    return writer->Finish();
  };
  v1::ModelInfo imported;
  ASSERT_TRUE(import("copy", bytes, &imported).ok());
  EXPECT_EQ(imported.name(), "copy");
  EXPECT_EQ(imported.version(), 1u);
  EXPECT_EQ(imported.state(), v1::ModelInfo::READY);
  EXPECT_EQ(imported.class_names_size(), 6000);
  ASSERT_TRUE(import("copy", bytes, &imported).ok());
  EXPECT_EQ(imported.version(), 2u);

  v1::Model amn = TinyPointwiseModel();  // An amn model carrying pointwise parameters.
  amn.mutable_info()->set_kind(v1::AMN);
  v1::Model mrf = TinyPointwiseModel();
  mrf.mutable_info()->set_kind(v1::RGBD_MRF);
  v1::Model no_params = TinyPointwiseModel();
  no_params.clear_pointwise();
  EXPECT_EQ(import("x", "not a model", &imported).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(import("x", "", &imported).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(import("", bytes, &imported).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(import("../x", bytes, &imported).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(import("x", amn.SerializeAsString(), &imported).error_code(), grpc::INVALID_ARGUMENT);
  // An RGBD_MRF model carrying pointwise parameters.
  EXPECT_EQ(import("x", mrf.SerializeAsString(), &imported).error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_EQ(import("x", no_params.SerializeAsString(), &imported).error_code(),
            grpc::INVALID_ARGUMENT);
  EXPECT_EQ(import("x", std::string(5 << 20, 'x'), &imported).error_code(),
            grpc::RESOURCE_EXHAUSTED);

  v1::DeleteModelRequest del;
  del.mutable_model()->set_name("copy");
  v1::DeleteModelResponse deleted;
  ASSERT_TRUE(stub_->DeleteModel(Context().get(), del, &deleted).ok());
  EXPECT_EQ(deleted.deleted_versions_size(), 2);
}

// Train a small CASCADE model from simulated scans alone (no clouds, no
// files), then Localize a held-out simulated scan through the server.
TEST_F(GrpcTest, LocalizeTrainsACascadeFromSimulatedScansAndReturnsPoses) {
  v1::TrainRequest train;
  train.set_kind(v1::CASCADE);
  train.set_model_name("objects");
  // The model of cascade_kind_test (16 scans, 6 stages).
  const std::map<std::string, std::string> parameters = {
      {"classes", "kurt"},           {"sim_scans", "16"},           {"stages", "6"},
      {"features_per_stage", "400"}, {"max_trees_per_stage", "30"}, {"min_neighbors", "1"}};
  train.mutable_parameters()->insert(parameters.begin(), parameters.end());
  v1::Job job;
  {
    auto context = Context();
    ASSERT_TRUE(stub_->Train(context.get(), train, &job).ok());
  }
  const v1::Job done = WaitForJob(job.id());
  ASSERT_EQ(done.state(), v1::Job::SUCCEEDED) << done.error();
  EXPECT_EQ(done.metrics().at("validation_points"), 0);

  sim::SimRequest request;
  request.family = "localization";
  request.sensor = "laser";
  request.seed = 3;  // Trained on 1001..1016; the small cascade finds this scan's robot.
  auto scan = sim::Simulate(request);
  ASSERT_TRUE(scan.ok()) << scan.status();
  ASSERT_TRUE(cloud::WritePcd(scan->output.cloud, (data_ / "scan.pcd").string()).ok());
  const sim::Object* kurt = nullptr;
  for (const auto& o : scan->scene.objects)
    if (o.label == 11) kurt = &o;
  ASSERT_NE(kurt, nullptr);

  v1::LocalizeRequest localize;
  v1::LocalizeResponse localized;
  localize.mutable_model()->set_name("objects");
  localize.mutable_cloud()->set_server_path("scan.pcd");
  grpc::Status status = stub_->Localize(Context().get(), localize, &localized);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(localized.model().kind(), v1::CASCADE);
  double nearest = 1e9;
  for (const v1::Detection& d : localized.detections()) {
    EXPECT_EQ(d.object_class(), "kurt");
    EXPECT_GT(d.image_box().width(), 0);
    if (!d.localized()) continue;
    EXPECT_GT(d.d(), 0);
    EXPECT_GE(d.quality(), 0);
    EXPECT_LE(d.quality(), 1);
    const auto& p = d.pose().position();
    nearest = std::min(nearest, std::hypot(p.x() - kurt->pose.translation().x(),
                                           p.y() - kurt->pose.translation().y(),
                                           p.z() - kurt->pose.translation().z()));
  }
  EXPECT_LT(nearest, 0.15);
  for (const char* stage : {"decode", "render", "detect", "raycast", "match", "evaluate", "total"})
    EXPECT_TRUE(localized.timing().seconds().contains(stage)) << stage;

  // Bad input, each with its code and the field named.
  const auto code = [&](const v1::LocalizeRequest& r) {
    v1::LocalizeResponse ignored;
    return stub_->Localize(Context().get(), r, &ignored);
  };
  v1::LocalizeRequest bad = localize;
  bad.add_object_classes("sofa");
  status = code(bad);
  EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_TRUE(absl::StrContains(status.error_message(), "object_classes[0]"))
      << status.error_message();
  bad = localize;
  (*bad.mutable_options())["yaw_starts"] = "0";
  EXPECT_EQ(code(bad).error_code(), grpc::INVALID_ARGUMENT);
  bad = localize;
  (*bad.mutable_options())["nope"] = "1";
  EXPECT_EQ(code(bad).error_code(), grpc::INVALID_ARGUMENT);
  bad = localize;
  bad.mutable_cloud()->set_server_path("planes.pcd");  // No reflectance.
  status = code(bad);
  EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_TRUE(absl::StrContains(status.error_message(), "'reflectance'")) << status.error_message();
  bad.mutable_cloud()->set_server_path("../secret.pcd");
  EXPECT_EQ(code(bad).error_code(), grpc::PERMISSION_DENIED);
  bad.mutable_cloud()->set_server_path("missing.pcd");
  EXPECT_EQ(code(bad).error_code(), grpc::NOT_FOUND);

  // A CASCADE model whose cascade XML is malformed does not import.
  v1::Model model;
  {
    std::ifstream in(store_ / "objects" / "1" / "model.pb", std::ios::binary);
    ASSERT_TRUE(model.ParseFromIstream(&in));
  }
  model.mutable_cascade()->mutable_classes(0)->set_depth_cascade("not xml");
  v1::ModelInfo imported;
  {
    auto context = Context();
    auto writer = stub_->ImportModel(context.get(), &imported);
    v1::ModelChunk part;
    part.mutable_info()->set_name("copy");
    part.set_data(model.SerializeAsString());
    ASSERT_LT(part.data().size(), 1u << 20);
    writer->Write(part);
    writer->WritesDone();
    status = writer->Finish();
  }
  EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_TRUE(absl::StrContains(status.error_message(), "depth_cascade")) << status.error_message();
}

}  // namespace
}  // namespace percept::server
