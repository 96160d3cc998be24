// libFuzzer target: a percept.v1.PointCloud off the wire, validated and
// converted as every perception RPC does (cloud::FromProto, ReadPoints,
// Pack, ToProto). Hostile strides, sizes, offsets and datatypes must give an
// error, never a crash or an out-of-bounds read (run under ASan).
#include <cstdint>
#include <cstdlib>

#include <google/protobuf/stubs/logging.h>

#include "core/cloud/proto_convert.h"
#include "percept/v1/cloud.pb.h"

// Invalid UTF-8 in string fields is an expected parse failure; protobuf's
// log line for each would bury the fuzzer's own report.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  percept::v1::PointCloud message;
  if (!message.ParseFromArray(data, static_cast<int>(size))) return 0;
  auto cloud = percept::cloud::FromProto(message);
  if (!cloud.ok()) return 0;
  auto points = percept::cloud::ReadPoints(*cloud);
  (void)points;
  const percept::cloud::PointCloud packed = percept::cloud::Pack(*cloud);
  if (packed.size() != cloud->size() || !packed.Validate().ok()) std::abort();
  percept::v1::PointCloud again;
  percept::cloud::ToProto(packed, &again);
  if (!percept::cloud::FromProto(again).ok()) std::abort();  // Our own output must load.
  return 0;
}
