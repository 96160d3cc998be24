// Load test of a real perceptd process on loopback: C clients (one channel
// each) label a cloud back to back for S seconds; reports throughput and
// latency percentiles, and the server's resident memory after a warm-up
// and at the end.
//
//   percept_load PERCEPTD [--clients 16] [--seconds 20] [--points 20000]
//                [--rss-bound-mb 64]
//
// Fails (exit 1) on any RPC error or when the server's resident memory grew
// by more than --rss-bound-mb between the end of the warm-up (the first
// quarter of the run) and the end. Latencies are reported, never judged.
// CI runs 20 s (ctest load_test); the figure is --seconds 60.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "clients/cli/rpc.h"
#include "core/cloud/proto_convert.h"
#include "server/store/model_store.h"
#include "tests/bench/proc_status.h"
#include "tests/integration/process.h"
#include "tests/server/test_util.h"

namespace percept {
namespace {
using Clock = std::chrono::steady_clock;

struct Options {
  std::string perceptd;
  int clients = 16;
  double seconds = 20;
  int points = 20000;
  double rss_bound_mb = 64;
};

bool Parse(int argc, char** argv, Options* o) {
  if (argc < 2) return false;
  o->perceptd = argv[1];
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    const bool ok = flag == "--clients"        ? absl::SimpleAtoi(value, &o->clients)
                    : flag == "--seconds"      ? absl::SimpleAtod(value, &o->seconds)
                    : flag == "--points"       ? absl::SimpleAtoi(value, &o->points)
                    : flag == "--rss-bound-mb" ? absl::SimpleAtod(value, &o->rss_bound_mb)
                                               : false;
    if (!ok) return false;
  }
  return o->clients >= 1 && o->seconds > 0 && o->points >= 1;
}

v1::LabelRequest Request(int points) {
  cloud::PointCloud cloud = server::testing::TwoPlanes(3, 2.0 / std::sqrt(points / 2.0));
  v1::LabelRequest request;
  request.mutable_model()->set_name("tiny");
  cloud::ToProto(cloud, request.mutable_cloud()->mutable_cloud());
  return request;
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<size_t>(q * values.size()))];
}

int Main(int argc, char** argv) {
  Options o;
  if (!Parse(argc, argv, &o)) {
    std::fprintf(stderr,
                 "usage: %s PERCEPTD [--clients N] [--seconds S] [--points P] [--rss-bound-mb M]\n",
                 argv[0]);
    return 2;
  }
  const std::string dir = testing::MakeTempDir("percept-load");
  {
    server::ModelStore::Options options;
    options.root = dir + "/store";
    auto store = server::ModelStore::Open(std::move(options));
    if (!store.ok() || !(*store)->Commit("tiny", server::testing::TinyPointwiseModel(2)).ok()) {
      return 2;
    }
  }
  std::string error;
  auto perceptd = testing::Perceptd::Start(o.perceptd, dir + "/store",
                                           {"--workers", "2", "--max-queued-requests",
                                            std::to_string(o.clients * 2), "--log-level", "warn"},
                                           dir + "/perceptd.log", 60, &error);
  if (!perceptd) {
    std::fprintf(stderr, "perceptd: %s\n", error.c_str());
    return 2;
  }
  const v1::LabelRequest request = Request(o.points);
  const auto start = Clock::now();
  const auto warm = start + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(o.seconds / 4));
  const auto end =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds));
  std::mutex mu;
  std::vector<double> latencies_ms;
  std::atomic<int> errors{0};
  std::string first_error;
  std::vector<std::thread> clients;
  for (int c = 0; c < o.clients; ++c) {
    clients.emplace_back([&] {
      auto stub = v1::Perception::NewStub(*cli::OpenChannel(perceptd->address(), {}));
      std::vector<double> mine;
      while (Clock::now() < end) {
        grpc::ClientContext context;
        cli::SetDeadline(context, 120);
        v1::LabelResponse response;
        const auto t0 = Clock::now();
        const grpc::Status status = stub->Label(&context, request, &response);
        mine.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        if (!status.ok() && errors++ == 0) {
          std::lock_guard lock(mu);
          first_error = cli::CodeName(status.error_code()) + ": " + status.error_message();
        }
      }
      std::lock_guard lock(mu);
      latencies_ms.insert(latencies_ms.end(), mine.begin(), mine.end());
    });
  }
  std::this_thread::sleep_until(warm);
  const long warm_kb = bench::StatusKb(perceptd->pid(), "VmRSS:");
  for (auto& t : clients) t.join();
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const long end_kb = bench::StatusKb(perceptd->pid(), "VmRSS:");
  const double growth_mb = (end_kb - warm_kb) / 1024.0;
  std::printf(
      "{\"clients\": %d, \"seconds\": %.1f, \"points\": %zu, \"requests\": %zu, \"errors\": %d, "
      "\"throughput_per_s\": %.1f, \"p50_ms\": %.1f, \"p99_ms\": %.1f, \"rss_after_warmup_mb\": "
      "%.1f, \"rss_end_mb\": %.1f, \"rss_growth_mb\": %.1f, \"rss_bound_mb\": %.1f}\n",
      o.clients, elapsed, cloud::FromProto(request.cloud().cloud())->size(), latencies_ms.size(),
      errors.load(), latencies_ms.size() / elapsed, Percentile(latencies_ms, 0.5),
      Percentile(latencies_ms, 0.99), warm_kb / 1024.0, end_kb / 1024.0, growth_mb, o.rss_bound_mb);
  const bool stopped = perceptd->Stop(30);
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
  if (errors > 0)
    std::fprintf(stderr, "FAIL: %d errors, first: %s\n", errors.load(), first_error.c_str());
  if (growth_mb > o.rss_bound_mb)
    std::fprintf(stderr, "FAIL: resident memory grew %.1f MB\n", growth_mb);
  if (!stopped) std::fprintf(stderr, "FAIL: perceptd did not stop cleanly on SIGTERM\n");
  const bool ok = errors == 0 && growth_mb <= o.rss_bound_mb && stopped && !latencies_ms.empty();
  std::printf("%d passed, %d failed\n", ok ? 1 : 0, ok ? 0 : 1);
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace percept

int main(int argc, char** argv) { return percept::Main(argc, argv); }
