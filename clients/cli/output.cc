#include "clients/cli/output.h"

#include <algorithm>
#include <map>

#include <google/protobuf/util/json_util.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/time.h"
#include "clients/cli/rpc.h"

namespace percept::cli {
namespace {

// Left-aligned columns sized to their widest cell.
std::string Table(const std::vector<std::vector<std::string>>& rows) {
  std::vector<size_t> widths;
  for (const auto& row : rows) {
    widths.resize(std::max(widths.size(), row.size()));
    for (size_t c = 0; c < row.size(); ++c) widths[c] = std::max(widths[c], row[c].size());
  }
  std::string out;
  for (const auto& row : rows) {
    std::string line;
    for (size_t c = 0; c < row.size(); ++c) {
      absl::StrAppend(&line, row[c],
                      c + 1 < row.size() ? std::string(widths[c] - row[c].size() + 2, ' ') : "");
    }
    absl::StrAppend(&out, line, "\n");
  }
  return out;
}

template <typename Map>
std::string FormatMap(const Map& map) {
  const std::map<std::string, typename Map::mapped_type> sorted(map.begin(), map.end());
  return absl::StrJoin(sorted, ", ", [](std::string* out, const auto& kv) {
    absl::StrAppend(out, kv.first, "=", kv.second);
  });
}

std::string StateName(const v1::ModelInfo& info) { return v1::ModelInfo::State_Name(info.state()); }

}  // namespace

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  return json;
}

std::string FormatTime(const google::protobuf::Timestamp& time) {
  if (time.seconds() == 0 && time.nanos() == 0) return "-";
  return absl::FormatTime("%Y-%m-%d %H:%M:%S", absl::FromUnixSeconds(time.seconds()),
                          absl::LocalTimeZone());
}

std::string ModelTable(const std::vector<v1::ModelInfo>& models) {
  std::vector<std::vector<std::string>> rows = {
      {"NAME", "VERSION", "KIND", "STATE", "CLASSES", "CREATED"}};
  for (const auto& m : models) {
    rows.push_back({m.name(), absl::StrCat(m.version()), KindName(m.kind()), StateName(m),
                    absl::StrJoin(m.class_names(), ","), FormatTime(m.created())});
  }
  return Table(rows);
}

std::string ModelDetails(const v1::ModelInfo& info) {
  std::vector<std::vector<std::string>> rows = {
      {"name:", info.name()},
      {"version:", absl::StrCat(info.version())},
      {"kind:", KindName(info.kind())},
      {"state:", StateName(info)},
      {"created:", FormatTime(info.created())},
      {"classes:", absl::StrJoin(info.class_names(), ", ")},
      {"size:", absl::StrCat(info.size_bytes(), " bytes")},
      {"training data:", info.training_data_digest()},
      {"job:", info.job_id()},
      {"hyper-parameters:", FormatMap(info.hyper_parameters())},
      {"validation:", FormatMap(info.validation_metrics())},
      {"training:", FormatMap(info.training_stats())},
  };
  if (!info.error().empty()) rows.push_back({"error:", info.error()});
  return Table(rows);
}

std::string JobTable(const std::vector<v1::Job>& jobs) {
  std::vector<std::vector<std::string>> rows = {
      {"ID", "STATE", "KIND", "MODEL", "PROGRESS", "STAGE", "CREATED"}};
  for (const auto& j : jobs) {
    rows.push_back({j.id(), v1::Job::State_Name(j.state()), KindName(j.kind()), j.model_name(),
                    absl::StrFormat("%.0f%%", 100 * j.fraction()), j.stage(),
                    FormatTime(j.created())});
  }
  return Table(rows);
}

std::string JobDetails(const v1::Job& job) {
  std::vector<std::vector<std::string>> rows = {
      {"id:", job.id()},
      {"state:", v1::Job::State_Name(job.state())},
      {"kind:", KindName(job.kind())},
      {"model:", job.model_name()},
      {"progress:",
       absl::StrFormat("%.0f%% %s %s", 100 * job.fraction(), job.stage(), job.message())},
      {"created:", FormatTime(job.created())},
      {"started:", FormatTime(job.started())},
      {"finished:", FormatTime(job.finished())},
  };
  if (job.model_version()) rows.push_back({"model version:", absl::StrCat(job.model_version())});
  if (!job.metrics().empty()) rows.push_back({"metrics:", FormatMap(job.metrics())});
  if (!job.error().empty()) {
    rows.push_back(
        {"error:", absl::StrCat(CodeName(static_cast<grpc::StatusCode>(job.error_code())), ": ",
                                job.error())});
  }
  return Table(rows);
}

}  // namespace percept::cli
