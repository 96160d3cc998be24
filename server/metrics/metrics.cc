#include "server/metrics/metrics.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"

namespace percept::server {
namespace {

std::string CodeName(absl::StatusCode code) { return absl::StatusCodeToString(code); }

std::string Labels(const std::vector<std::pair<std::string, std::string>>& labels) {
  if (labels.empty()) return "";
  std::string out = "{";
  for (size_t i = 0; i < labels.size(); ++i) {
    absl::StrAppend(&out, i ? "," : "", labels[i].first, "=\"", EscapeLabel(labels[i].second),
                    "\"");
  }
  return out + "}";
}

void Header(std::string* out, absl::string_view name, absl::string_view type,
            absl::string_view help) {
  absl::StrAppend(out, "# HELP ", name, " ", help, "\n# TYPE ", name, " ", type, "\n");
}

}  // namespace

std::string EscapeLabel(absl::string_view value) {
  return absl::StrReplaceAll(value, {{"\\", "\\\\"}, {"\"", "\\\""}, {"\n", "\\n"}});
}

Metrics& Metrics::Global() {
  static Metrics* metrics = new Metrics();  // Never destroyed: calls may end during exit.
  return *metrics;
}

void Metrics::Started(absl::string_view rpc) {
  std::lock_guard lock(mu_);
  auto it = rpcs_.find(rpc);
  if (it == rpcs_.end()) it = rpcs_.emplace(std::string(rpc), Rpc{}).first;
  ++it->second.in_flight;
}

void Metrics::Finished(absl::string_view rpc, absl::StatusCode code, double seconds) {
  std::lock_guard lock(mu_);
  auto it = rpcs_.find(rpc);
  if (it == rpcs_.end()) it = rpcs_.emplace(std::string(rpc), Rpc{}).first;
  Rpc& r = it->second;
  --r.in_flight;
  ++r.by_code[code];
  size_t bucket = 0;
  while (bucket < kBuckets.size() && seconds > kBuckets[bucket]) ++bucket;
  ++r.buckets[bucket];
  r.seconds_sum += seconds;
  ++r.count;
}

int64_t Metrics::InFlight(absl::string_view rpc) const {
  std::lock_guard lock(mu_);
  const auto it = rpcs_.find(rpc);
  return it == rpcs_.end() ? 0 : it->second.in_flight;
}

int Metrics::AddCollector(Collector collector) {
  std::lock_guard lock(collectors_mu_);
  collectors_[next_handle_] = std::move(collector);
  return next_handle_++;
}

void Metrics::RemoveCollector(int handle) {
  std::lock_guard lock(collectors_mu_);
  collectors_.erase(handle);
}

void Metrics::RenderRequests(std::string* out) const {
  Header(out, "percept_requests_total", "counter", "RPCs finished, by final status code.");
  for (const auto& [rpc, r] : rpcs_) {
    for (const auto& [code, n] : r.by_code) {
      absl::StrAppend(out, "percept_requests_total",
                      Labels({{"rpc", rpc}, {"code", CodeName(code)}}), " ", n, "\n");
    }
  }
  Header(out, "percept_request_errors_total", "counter",
         "RPCs finished with a status other than OK.");
  for (const auto& [rpc, r] : rpcs_) {
    for (const auto& [code, n] : r.by_code) {
      if (code == absl::StatusCode::kOk) continue;
      absl::StrAppend(out, "percept_request_errors_total",
                      Labels({{"rpc", rpc}, {"code", CodeName(code)}}), " ", n, "\n");
    }
  }
  Header(out, "percept_request_duration_seconds", "histogram", "RPC latency, seconds.");
  for (const auto& [rpc, r] : rpcs_) {
    uint64_t cumulative = 0;
    for (size_t b = 0; b <= kBuckets.size(); ++b) {
      cumulative += r.buckets[b];
      const std::string le = b < kBuckets.size() ? absl::StrCat(kBuckets[b]) : "+Inf";
      absl::StrAppend(out, "percept_request_duration_seconds_bucket",
                      Labels({{"rpc", rpc}, {"le", le}}), " ", cumulative, "\n");
    }
    absl::StrAppend(out, "percept_request_duration_seconds_sum", Labels({{"rpc", rpc}}), " ",
                    r.seconds_sum, "\n", "percept_request_duration_seconds_count",
                    Labels({{"rpc", rpc}}), " ", r.count, "\n");
  }
  Header(out, "percept_requests_in_flight", "gauge", "RPCs started and not yet finished.");
  for (const auto& [rpc, r] : rpcs_) {
    absl::StrAppend(out, "percept_requests_in_flight", Labels({{"rpc", rpc}}), " ", r.in_flight,
                    "\n");
  }
}

std::string Metrics::Render() const {
  std::string out;
  {
    std::lock_guard lock(mu_);
    RenderRequests(&out);
  }
  std::lock_guard lock(collectors_mu_);  // Not mu_: collectors take their own locks.
  for (const auto& [handle, collector] : collectors_) {
    for (const Gauge& gauge : collector()) {
      Header(&out, gauge.name, "gauge", gauge.help);
      for (const Sample& sample : gauge.samples) {
        absl::StrAppend(&out, gauge.name, Labels(sample.labels), " ", sample.value, "\n");
      }
    }
  }
  return out;
}

}  // namespace percept::server
