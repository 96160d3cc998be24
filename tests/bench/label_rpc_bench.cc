// Label of a real Oakland scan (oakland_part3_ao, ~100 k points; its first
// 10 k points; 10 copies side by side, ~1 M points) by a pointwise model,
// in-process and through perceptd, in one run so that the ratio compares
// like with like: the same model, the same cloud, the same machine state.
// "Through perceptd" is the server library started in this process on
// 127.0.0.1:0 and called over a loopback TCP channel, so it pays
// serialization, transport, validation and the worker-pool hand-off.
// "transport_floor" sends the same request bytes to an echo service on a
// second loopback server, which answers with as many bytes as the real
// Label response has: what gRPC alone costs for that traffic.
// Needs $PERCEPT_SHARED_DATA/oakland; skips with an error without it.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <malloc.h>
#include <unistd.h>

#include <benchmark/benchmark.h>
#include <grpcpp/generic/async_generic_service.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include "core/cloud/io.h"
#include "core/cloud/label_map.h"
#include "core/cloud/proto_convert.h"
#include "core/pointwise/pointwise.h"
#include "percept/v1/perception.grpc.pb.h"
#include "server/metrics/metrics.h"
#include "server/server.h"
#include "tests/oakland_data.h"

namespace percept {
namespace {

namespace fs = std::filesystem;

// Answers every call of any method with `reply_bytes` zero bytes, after
// reading the request: gRPC's own cost for a request and a response.
class EchoService final : public grpc::CallbackGenericService {
 public:
  std::atomic<size_t> reply_bytes{0};
  grpc::ServerGenericBidiReactor* CreateReactor(grpc::GenericCallbackServerContext*) override {
    return new Reactor(reply_bytes.load());
  }

 private:
  class Reactor final : public grpc::ServerGenericBidiReactor {
   public:
    explicit Reactor(size_t bytes) : reply_(std::string(bytes, '\0')) { StartRead(&request_); }
    void OnReadDone(bool ok) override {
      if (!ok) return Finish(grpc::Status::OK);
      grpc::Slice slice(reply_);
      response_ = grpc::ByteBuffer(&slice, 1);
      StartWrite(&response_);
    }
    void OnWriteDone(bool) override { Finish(grpc::Status::OK); }
    void OnDone() override { delete this; }

   private:
    std::string reply_;
    grpc::ByteBuffer request_, response_;
  };
};

// The scan cut to `points` (a prefix) or repeated side by side up to it.
cloud::PointCloud Resized(const cloud::PointCloud& scan, size_t points) {
  cloud::PointCloud out = scan;
  out.height = 1;
  out.width = static_cast<uint32_t>(points);
  out.row_step = out.width * out.point_step;
  out.data.resize(out.row_step);
  const auto xyz = *cloud::ReadPoints(scan);
  float span = 0;
  for (const auto& p : xyz) span = std::isfinite(p.x()) ? std::max(span, std::abs(p.x())) : span;
  const cloud::Field* x = scan.FindField("x");
  for (size_t i = scan.size(); i < points; ++i) {
    std::memcpy(out.PointData(i), scan.PointData(i % scan.size()), scan.point_step);
    float value;
    std::memcpy(&value, out.PointData(i) + x->offset, sizeof(value));
    value += 3 * span * static_cast<float>(i / scan.size());
    std::memcpy(out.PointData(i) + x->offset, &value, sizeof(value));
  }
  return out;
}

struct Fixture {
  cloud::PointCloud cloud;                     // The whole scan.
  std::map<size_t, cloud::PointCloud> clouds;  // By point count.
  std::map<size_t, v1::LabelRequest> requests;
  std::map<size_t, std::string> request_bytes;
  std::map<size_t, size_t> response_bytes;
  EchoService echo;
  std::unique_ptr<grpc::Server> echo_server;
  std::unique_ptr<grpc::GenericStub> echo_stub;
  pointwise::Model model;
  fs::path store;
  std::unique_ptr<server::Server> server;
  std::unique_ptr<v1::Perception::Stub> stub;
  v1::LabelRequest request;

  ~Fixture() {
    if (echo_server) echo_server->Shutdown();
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

constexpr size_t kSizes[] = {10'000, 100'000, 1'000'000};
#ifdef PERCEPT_BENCH_SERVICE
constexpr bool kServiceSizes = true;
#else
constexpr bool kServiceSizes = false;
#endif

// The clouds and requests of every size, the size of each real Label
// response, and the echo server of the transport floor.
bool PrepareSizes(Fixture& f) {
  for (size_t points : kSizes) {
    f.clouds[points] = Resized(f.cloud, points);
    v1::LabelRequest& request = f.requests[points];
    request.mutable_model()->set_name("bench");
    cloud::ToProto(f.clouds[points], request.mutable_cloud()->mutable_cloud());
    f.request_bytes[points] = request.SerializeAsString();
    grpc::ClientContext context;
    v1::LabelResponse response;
    if (!f.stub->Label(&context, request, &response).ok()) return false;
    f.response_bytes[points] = response.ByteSizeLong();
  }
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.SetMaxReceiveMessageSize(-1);
  builder.RegisterCallbackGenericService(&f.echo);
  f.echo_server = builder.BuildAndStart();
  if (!f.echo_server || port == 0) return false;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  f.echo_stub = std::make_unique<grpc::GenericStub>(grpc::CreateCustomChannel(
      "127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials(), args));
  return true;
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
    args.SetMaxReceiveMessageSize(-1);
    args.SetMaxSendMessageSize(-1);
    f->stub = v1::Perception::NewStub(
        grpc::CreateCustomChannel(f->server->address(), grpc::InsecureChannelCredentials(), args));
    if (!ImportModel(*f, *map)) return nullptr;
    f->request.mutable_model()->set_name("bench");
    cloud::ToProto(f->cloud, f->request.mutable_cloud()->mutable_cloud());
    if (kServiceSizes && !PrepareSizes(*f)) return nullptr;
    return f;
  }();
  if (!fixture) *error = "needs $PERCEPT_SHARED_DATA/oakland and a startable in-process perceptd";
  return fixture.get();
}

void SetPointRate(benchmark::State& state, size_t points) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * points));
  state.counters["points"] = static_cast<double>(points);
}

// `points` 0: the whole scan.
const cloud::PointCloud& CloudOf(const Fixture& f, size_t points) {
  return points == 0 ? f.cloud : f.clouds.at(points);
}

void InProcess(benchmark::State& state, size_t points) {
  std::string error;
  const Fixture* f = GetFixture(&error);
  if (!f) return state.SkipWithError(error.c_str());
  const cloud::PointCloud& cloud = CloudOf(*f, points);
  for (auto _ : state) {
    auto labeling = pointwise::Label(f->model, cloud);
    if (!labeling.ok())
      return state.SkipWithError(std::string(labeling.status().message()).c_str());
    benchmark::DoNotOptimize(labeling->labels.data());
  }
  SetPointRate(state, cloud.size());
}

void ThroughPerceptd(benchmark::State& state, size_t points) {
  std::string error;
  const Fixture* f = GetFixture(&error);
  if (!f) return state.SkipWithError(error.c_str());
  const v1::LabelRequest& request = points == 0 ? f->request : f->requests.at(points);
  for (auto _ : state) {
    grpc::ClientContext context;
    v1::LabelResponse response;
    grpc::Status status = f->stub->Label(&context, request, &response);
    if (!status.ok()) return state.SkipWithError(status.error_message().c_str());
    benchmark::DoNotOptimize(response.labels().data());
  }
  SetPointRate(state, CloudOf(*f, points).size());
}

std::string Concat(const std::vector<grpc::Slice>& slices) {
  std::string out;
  for (const auto& s : slices) out.append(reinterpret_cast<const char*>(s.begin()), s.size());
  return out;
}

// The same request bytes out and as many response bytes back as Label's,
// through the echo service: the client serializes the LabelRequest and
// parses the answer as a LabelResponse, as a Label client does; the
// server does no work.
void TransportFloor(benchmark::State& state, size_t points) {
  std::string error;
  Fixture* f = const_cast<Fixture*>(GetFixture(&error));
  if (!f) return state.SkipWithError(error.c_str());
  f->echo.reply_bytes = f->response_bytes.at(points);
  const v1::LabelRequest& request = f->requests.at(points);
  for (auto _ : state) {
    const std::string bytes = request.SerializeAsString();
    grpc::Slice slice(bytes);
    grpc::ByteBuffer out(&slice, 1), in;
    grpc::ClientContext context;
    std::promise<grpc::Status> done;
    f->echo_stub->UnaryCall(&context, "/percept.bench.Echo/Echo", grpc::StubOptions(), &out, &in,
                            [&done](grpc::Status status) { done.set_value(std::move(status)); });
    const grpc::Status status = done.get_future().get();
    if (!status.ok()) return state.SkipWithError(status.error_message().c_str());
    std::vector<grpc::Slice> slices;
    in.Dump(&slices);
    v1::LabelResponse parsed;
    benchmark::DoNotOptimize(parsed.ParseFromString(Concat(slices)));
  }
  state.counters["response_bytes"] = static_cast<double>(f->response_bytes.at(points));
  SetPointRate(state, points);
}

// A Label of 1 M points given a deadline of `deadline_ms`: the time from
// the client's DEADLINE_EXCEEDED to the server's call finishing (its work
// stopped and unwound), and the heap in use before and after (mallinfo2:
// what the stopped work left allocated).
void CancelToFree(benchmark::State& state, size_t deadline_ms) {
  std::string error;
  const Fixture* f = GetFixture(&error);
  if (!f) return state.SkipWithError(error.c_str());
  const v1::LabelRequest& request = f->requests.at(1'000'000);
  const size_t heap_before = mallinfo2().uordblks;
  double slowest_ms = 0;
  for (auto _ : state) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(deadline_ms));
    v1::LabelResponse response;
    const grpc::Status status = f->stub->Label(&context, request, &response);
    if (status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED) {
      return state.SkipWithError("the Label finished before its deadline");
    }
    const auto expired = std::chrono::steady_clock::now();
    while (server::Metrics::Global().InFlight("Label") > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - expired).count();
    slowest_ms = std::max(slowest_ms, 1000 * seconds);
    state.SetIterationTime(seconds);
  }
  state.counters["slowest_ms"] = slowest_ms;
  state.counters["heap_before_mb"] = static_cast<double>(heap_before) / 1e6;
  state.counters["heap_after_mb"] = static_cast<double>(mallinfo2().uordblks) / 1e6;
}

// percept_bench_label_rpc: the whole scan, in-process and through perceptd
// (the pointwise section). percept_bench_service (PERCEPT_BENCH_SERVICE):
// 10 k / 100 k / 1 M points, plus the transport floor (the service section).
const bool kRegistered = [] {
  const auto add = [](const std::string& name, void (*fn)(benchmark::State&, size_t),
                      size_t points) {
    benchmark::RegisterBenchmark(name.c_str(), [fn, points](benchmark::State& s) { fn(s, points); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  };
  if (!kServiceSizes) {
    add("label/in_process", InProcess, 0);
    add("label/through_perceptd", ThroughPerceptd, 0);
    return true;
  }
  for (size_t points : kSizes) {
    const std::string suffix = "/" + std::to_string(points);
    add("service/in_process" + suffix, InProcess, points);
    add("service/through_perceptd" + suffix, ThroughPerceptd, points);
    add("service/transport_floor" + suffix, TransportFloor, points);
  }
  for (size_t deadline_ms : {250, 1000, 2000}) {
    const std::string name = "service/deadline_to_free/1000000/" + std::to_string(deadline_ms);
    benchmark::RegisterBenchmark(
        name.c_str(), [deadline_ms](benchmark::State& s) { CancelToFree(s, deadline_ms); })
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(3);
  }
  return true;
}();

}  // namespace
}  // namespace percept

BENCHMARK_MAIN();
