// libFuzzer target: model loading (what ImportModel and a store restart do
// with model.pb): a percept.v1.Model is parsed and handed to its kind's
// loader; a model that loads must label a small cloud without crashing.
#include <cstdint>
#include <cstdlib>

#include <google/protobuf/stubs/logging.h>

#include "core/cloud/point_cloud.h"
#include "percept/v1/model.pb.h"
#include "server/kinds/kind.h"

// Invalid UTF-8 in string fields is an expected parse failure; protobuf's
// log line for each would bury the fuzzer's own report.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  percept::v1::Model model;
  if (!model.ParseFromArray(data, static_cast<int>(size))) return 0;
  auto runtime = percept::server::kinds::LoadRuntime(model);
  if (!runtime.ok() || !(*runtime)->CanLabel()) return 0;
  percept::cloud::Points points;
  for (int i = 0; i < 64; ++i) {
    points.emplace_back(0.1f * static_cast<float>(i % 8), 0.1f * static_cast<float>(i / 8),
                        0.01f * static_cast<float>(i % 3));
  }
  const percept::cloud::PointCloud cloud = percept::cloud::FromPoints(points);
  auto labeling = (*runtime)->Label(cloud, percept::CancelToken());
  if (labeling.ok() && labeling->labels.size() != cloud.size()) std::abort();
  return 0;
}
