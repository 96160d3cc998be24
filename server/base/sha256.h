// SHA-256 over a stream of bytes (OpenSSL's libcrypto): the training data
// digest of ModelInfo, taken over every input file's bytes and every inline
// cloud's serialized message, in request order.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/status.h"

namespace percept::server {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void Update(absl::string_view bytes);
  // Hashes the file's content, read in blocks.
  absl::Status UpdateFile(const std::filesystem::path& path);
  // 64 lowercase hex digits; ends the stream (call once).
  std::string HexDigest();

 private:
  struct Context;
  std::unique_ptr<Context> context_;
};

}  // namespace percept::server
