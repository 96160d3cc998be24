// Label of one real Oakland scan (oakland_part3_ao, ~100 k points) by a
// pointwise model, in-process and through perceptd, in one run so that the
// ratio compares like with like: the same model, the same cloud, the same
// machine state. "Through perceptd" is the server library started in this
// process on 127.0.0.1:0 and called over a loopback TCP channel, so it pays
// serialization, transport, validation and the worker-pool hand-off.
// Needs $PERCEPT_SHARED_DATA/oakland; skips with an error without it.
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <system_error>

#include <unistd.h>

#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/cloud/proto_convert.h"
#include "core/pointwise/pointwise.h"
#include "percept/v1/perception.grpc.pb.h"
#include "server/server.h"
#include "tests/oakland_data.h"

namespace percept {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  cloud::PointCloud cloud;
  pointwise::Model model;
  fs::path store;
  std::unique_ptr<server::Server> server;
  std::unique_ptr<v1::Perception::Stub> stub;
  v1::LabelRequest request;

  ~Fixture() {
    if (server) server->Shutdown();
    std::error_code ignored;
    if (!store.empty()) fs::remove_all(store, ignored);
  }
};

absl::StatusOr<pointwise::Model> TrainSmallModel(const cloud::LabelMap& map) {
  auto training = cloud::ReadOakland(testdata::OaklandFile("am")->string());
  if (!training.ok()) return training.status();
  auto labeled = cloud::ApplyLabelMap(*std::move(training), map);
  if (!labeled.ok()) return labeled.status();
  pointwise::Options options;
  options.max_training_points = 30000;
  options.max_iterations = 100;
  return pointwise::Train({*std::move(labeled)}, map.class_names(), options);
}

bool ImportModel(Fixture& f, const cloud::LabelMap& map) {
  v1::Model model;
  model.mutable_info()->set_kind(v1::POINTWISE);
  for (const auto& name : f.model.class_names()) model.mutable_info()->add_class_names(name);
  f.model.ToProto(model.mutable_pointwise());
  cloud::ToProto(map, model.mutable_label_map());
  grpc::ClientContext context;
  v1::ModelInfo info;
  auto writer = f.stub->ImportModel(&context, &info);
  v1::ModelChunk chunk;
  chunk.mutable_info()->set_name("bench");
  chunk.set_data(model.SerializeAsString());
  writer->Write(chunk);
  writer->WritesDone();
  return writer->Finish().ok();
}

const Fixture* GetFixture(std::string* error) {
  static const std::unique_ptr<Fixture> fixture = [&]() -> std::unique_ptr<Fixture> {
    if (!testdata::OaklandFile("ao") || !testdata::OaklandFile("am")) return nullptr;
    auto map = cloud::LabelMap::Load(testdata::OaklandLabelMapPath());
    auto scan = cloud::ReadOakland(testdata::OaklandFile("ao")->string());
    if (!map.ok() || !scan.ok()) return nullptr;
    auto model = TrainSmallModel(*map);
    if (!model.ok()) return nullptr;
    spdlog::set_level(spdlog::level::warn);
    auto f = std::make_unique<Fixture>();
    f->cloud = *std::move(scan);
    f->model = *std::move(model);
    f->store = fs::temp_directory_path() / ("percept_bench_store_" + std::to_string(getpid()));
    server::ServerConfig config;
    config.listen = "127.0.0.1:0";
    config.model_store = f->store.string();
    auto started = server::Server::Start(config);
    if (!started.ok()) return nullptr;
    f->server = *std::move(started);
    f->server->WaitUntilServing();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    args.SetMaxSendMessageSize(64 << 20);
    f->stub = v1::Perception::NewStub(
        grpc::CreateCustomChannel(f->server->address(), grpc::InsecureChannelCredentials(), args));
    if (!ImportModel(*f, *map)) return nullptr;
    f->request.mutable_model()->set_name("bench");
    cloud::ToProto(f->cloud, f->request.mutable_cloud()->mutable_cloud());
    return f;
  }();
  if (!fixture) *error = "needs $PERCEPT_SHARED_DATA/oakland and a startable in-process perceptd";
  return fixture.get();
}

void SetPointRate(benchmark::State& state, size_t points) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * points));
  state.counters["points"] = static_cast<double>(points);
}

void BM_LabelInProcess(benchmark::State& state) {
  std::string error;
  const Fixture* f = GetFixture(&error);
  if (!f) return state.SkipWithError(error.c_str());
  for (auto _ : state) {
    auto labeling = pointwise::Label(f->model, f->cloud);
    if (!labeling.ok())
      return state.SkipWithError(std::string(labeling.status().message()).c_str());
    benchmark::DoNotOptimize(labeling->labels.data());
  }
  SetPointRate(state, f->cloud.size());
}

void BM_LabelThroughPerceptd(benchmark::State& state) {
  std::string error;
  const Fixture* f = GetFixture(&error);
  if (!f) return state.SkipWithError(error.c_str());
  for (auto _ : state) {
    grpc::ClientContext context;
    v1::LabelResponse response;
    grpc::Status status = f->stub->Label(&context, f->request, &response);
    if (!status.ok()) return state.SkipWithError(status.error_message().c_str());
    benchmark::DoNotOptimize(response.labels().data());
  }
  SetPointRate(state, f->cloud.size());
}

BENCHMARK(BM_LabelInProcess)
    ->Name("label/in_process")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_LabelThroughPerceptd)
    ->Name("label/through_perceptd")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace percept

BENCHMARK_MAIN();
