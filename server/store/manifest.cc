#include "server/store/manifest.h"

#include <google/protobuf/util/time_util.h>

#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "server/kinds/kind.h"

namespace percept::server {
namespace {

void AppendMetrics(absl::string_view title,
                   const google::protobuf::Map<std::string, double>& values, std::string* text) {
  const std::map<std::string, double> sorted(values.begin(), values.end());
  absl::StrAppend(text, title, ":\n");
  for (const auto& [key, value] : sorted) absl::StrAppend(text, "  ", key, " = ", value, "\n");
}

}  // namespace

std::string FormatManifest(const v1::Model& model) {
  const auto& info = model.info();
  std::string text = absl::StrCat(
      "# percept model manifest (informational; model.pb is authoritative)\n",
      "name: ", info.name(), "\n", "version: ", info.version(), "\n",
      "kind: ", kinds::KindName(info.kind()), "\n",
      "created: ", google::protobuf::util::TimeUtil::ToString(info.created()), "\n",
      "training_data_digest: ",
      info.training_data_digest().empty() ? "none" : "sha256:" + info.training_data_digest(), "\n",
      "job_id: ", info.job_id(), "\n", "classes: ", absl::StrJoin(info.class_names(), ", "), "\n");
  const std::map<std::string, std::string> params(info.hyper_parameters().begin(),
                                                  info.hyper_parameters().end());
  absl::StrAppend(&text, "hyper_parameters:\n");
  for (const auto& [key, value] : params) absl::StrAppend(&text, "  ", key, " = ", value, "\n");
  AppendMetrics("validation_metrics", info.validation_metrics(), &text);
  AppendMetrics("training_stats", info.training_stats(), &text);
  absl::StrAppend(&text, "label_map: ", model.label_map().name(), "\n");
  for (const auto& c : model.label_map().classes()) {
    absl::StrAppend(&text, "  ", c.name(), ": ", absl::StrJoin(c.source_ids(), " "), "\n");
  }
  return text;
}

}  // namespace percept::server
