// libFuzzer target: the cloud file readers (PCD ascii/binary/compressed,
// PLY, Oakland .xyz_label_conf, 3DTK .3d). The first byte picks the reader;
// the rest is the file. A reader must return an error or a cloud that
// validates and whose points can be read.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/cloud/io.h"

namespace {

const std::string& ScratchPath() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir ? dir : "/tmp") + "/percept_fuzz_" + std::to_string(getpid());
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kExtensions[] = {".pcd", ".ply", ".xyz_label_conf", ".3d"};
  const std::string path = ScratchPath() + kExtensions[data[0] % 4];
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return 0;
  std::fwrite(data + 1, 1, size - 1, file);
  std::fclose(file);
  auto cloud = percept::cloud::ReadCloud(path);
  std::remove(path.c_str());
  if (!cloud.ok()) return 0;
  if (!cloud->Validate().ok()) std::abort();  // A reader produced an invalid cloud.
  auto points = percept::cloud::ReadPoints(*cloud);
  if (points.ok() && points->size() != cloud->size()) std::abort();
  return 0;
}
