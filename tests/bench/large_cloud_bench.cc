// A large cloud labeled end to end through a real perceptd process: the
// cloud is uploaded by UploadCloud in 4 MiB chunks and labeled by upload_id;
// prints the server's peak resident memory (VmHWM of /proc/PID/status) next
// to the cloud's size, the number the README states as the memory bound.
//
//   percept_large_cloud build/bin/perceptd [POINTS]      (default 10 M)
//
// The cloud is n x n tiles of 800 points (two labeled 2 m planes, 4 m
// apart), x y z float32 + label int32: 16 bytes a point. Prints one JSON
// object. Takes about a minute for 10 M points on two cores.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "clients/cli/rpc.h"
#include "core/cloud/proto_convert.h"
#include "server/store/model_store.h"
#include "tests/bench/proc_status.h"
#include "tests/integration/process.h"
#include "tests/server/test_util.h"

namespace percept {
namespace {

using bench::StatusKb;

cloud::PointCloud Tiles(size_t points) {
  const cloud::PointCloud tile = server::testing::TwoPlanes(7);
  const int n = static_cast<int>(std::ceil(std::sqrt(double(points) / tile.size())));
  cloud::PointCloud out = tile;
  out.width = static_cast<uint32_t>(points);
  out.row_step = out.width * out.point_step;
  out.data.resize(out.row_step);
  for (size_t at = 0; at < points; ++at) {
    const size_t t = at / tile.size(), p = at % tile.size();
    float xy[2];
    std::memcpy(out.PointData(at), tile.PointData(p), tile.point_step);
    std::memcpy(xy, tile.PointData(p), sizeof(xy));
    xy[0] += 4.0f * static_cast<float>(t % n);
    xy[1] += 4.0f * static_cast<float>(t / n);
    std::memcpy(out.PointData(at), xy, sizeof(xy));
  }
  return out;
}

double Since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int Main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s PERCEPTD [POINTS]\n", argv[0]);
    return 1;
  }
  size_t points = 10'000'000;
  if (argc > 2 && !absl::SimpleAtoi(argv[2], &points)) return 1;
  const std::string dir = testing::MakeTempDir("percept-large-cloud");
  {
    server::ModelStore::Options options;
    options.root = dir + "/store";
    auto store = server::ModelStore::Open(std::move(options));
    if (!store.ok() || !(*store)->Commit("tiny", server::testing::TinyPointwiseModel(2)).ok()) {
      return 1;
    }
  }
  v1::PointCloud message;
  cloud::ToProto(Tiles(points), &message);
  const size_t bytes = message.data().size();
  const int upload_mb = static_cast<int>((bytes >> 20) + 64);
  std::string error;
  auto perceptd = testing::Perceptd::Start(
      argv[1], dir + "/store",
      {"--upload-memory-mb", std::to_string(upload_mb), "--log-level", "warn"},
      dir + "/perceptd.log", 60, &error);
  if (!perceptd) {
    std::fprintf(stderr, "perceptd: %s\n", error.c_str());
    return 1;
  }
  const long idle_kb = StatusKb(perceptd->pid(), "VmRSS:");
  auto stub = cli::Connect(perceptd->address());
  const auto upload_start = std::chrono::steady_clock::now();
  v1::Upload upload;
  grpc::Status status = cli::UploadCloud(*stub, message, &upload, size_t{4} << 20);
  const double upload_s = Since(upload_start);
  message.clear_data();
  if (!status.ok()) {
    std::fprintf(stderr, "upload: %s\n", status.error_message().c_str());
    return 2;
  }
  v1::LabelRequest request;
  request.mutable_model()->set_name("tiny");
  request.mutable_cloud()->set_upload_id(upload.upload_id());
  grpc::ClientContext context;
  cli::SetDeadline(context, 3600);
  v1::LabelResponse response;
  const auto label_start = std::chrono::steady_clock::now();
  status = stub->Label(&context, request, &response);
  const double label_s = Since(label_start);
  if (!status.ok() || response.labels_size() != static_cast<int>(points)) {
    std::fprintf(stderr, "label: %s\n", status.error_message().c_str());
    return 2;
  }
  const long peak_kb = StatusKb(perceptd->pid(), "VmHWM:");
  std::printf(
      "{\"points\": %zu, \"cloud_mb\": %.1f, \"upload_s\": %.2f, \"label_s\": %.2f, "
      "\"idle_rss_mb\": %.1f, \"peak_rss_mb\": %.1f, \"peak_over_cloud\": %.2f}\n",
      points, bytes / 1048576.0, upload_s, label_s, idle_kb / 1024.0, peak_kb / 1024.0,
      peak_kb * 1024.0 / bytes);
  perceptd->Stop(30);
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
  return 0;
}

}  // namespace
}  // namespace percept

int main(int argc, char** argv) { return percept::Main(argc, argv); }
