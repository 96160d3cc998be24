// Request metrics of perceptd in the Prometheus text exposition format
// (version 0.0.4), rendered by hand because Debian 12 packages no
// Prometheus client library for C++.
//
// Every RPC goes through CallScope (handlers/call.h), which reports its start
// and end here: per RPC the requests by final status code, the errors (any
// code but OK) by code, a latency histogram and the requests in flight.
// State that exists elsewhere (queue depths, jobs by state, model versions
// by state, uploads) is read when scraped, from collectors the Server adds.
//
// One registry per process (Metrics::Global()): perceptd runs one Server.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace percept::server {

class Metrics {
 public:
  // Upper bounds of the latency buckets, seconds (+Inf is implied).
  static constexpr std::array<double, 14> kBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1,
                                                      0.25,  0.5,    1,     2.5,  5,     10,   60};

  // One sample of a gauge: label pairs and a value.
  struct Sample {
    std::vector<std::pair<std::string, std::string>> labels;
    double value = 0;
  };
  struct Gauge {
    std::string name;  // e.g. "percept_queue_depth"
    std::string help;
    std::vector<Sample> samples;
  };
  using Collector = std::function<std::vector<Gauge>()>;

  static Metrics& Global();

  void Started(absl::string_view rpc);
  void Finished(absl::string_view rpc, absl::StatusCode code, double seconds);

  // Calls of `rpc` started and not yet finished.
  int64_t InFlight(absl::string_view rpc) const;

  // Returns a handle for RemoveCollector.
  int AddCollector(Collector collector);
  void RemoveCollector(int handle);

  // The whole exposition: counters, histograms, in-flight gauges, then every
  // collector's gauges.
  std::string Render() const;

 private:
  struct Rpc {
    std::map<absl::StatusCode, uint64_t> by_code;
    std::array<uint64_t, kBuckets.size() + 1> buckets{};  // Non-cumulative; last is +Inf.
    double seconds_sum = 0;
    uint64_t count = 0;
    int64_t in_flight = 0;
  };
  void RenderRequests(std::string* out) const;

  mutable std::mutex mu_;
  std::map<std::string, Rpc, std::less<>> rpcs_;
  // Held while collectors run, so that RemoveCollector returns only once
  // its collector can no longer be running.
  mutable std::mutex collectors_mu_;
  std::map<int, Collector> collectors_;
  int next_handle_ = 1;
};

// Escapes a label value for the text format (backslash, quote, newline).
std::string EscapeLabel(absl::string_view value);

}  // namespace percept::server
