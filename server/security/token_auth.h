// Bearer-token authentication and per-RPC authorization of perceptd.
//
// Tokens come from a file (--auth-tokens-file), one per line:
//   <token> <role>      role: "reader" or "admin"; '#' starts a comment
// A token is at least 16 characters of [A-Za-z0-9._~+/=-] (e.g. `openssl
// rand -hex 32`). Clients send "authorization: Bearer <token>" metadata.
//   reader  every RPC except the ones that change the store or the jobs
//   admin   every RPC, including Train, CancelJob, DeleteModel, ImportModel
// A missing or unknown token is UNAUTHENTICATED; a known token whose role
// may not call the RPC is PERMISSION_DENIED (gRPC's definitions: the caller
// is not identified / is identified but not allowed). Tokens are compared
// as SHA-256 digests with CRYPTO_memcmp against every configured token, so
// the time taken says nothing about how much of a token matched. Neither
// tokens nor their digests appear in any message or log line.
//
// grpc.health.v1 and reflection are not covered: probes (Kubernetes, load
// balancers) carry no token.
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace percept::server {

class TokenAuth {
 public:
  enum class Role { kReader, kAdmin };

  // INVALID_ARGUMENT naming the line for a malformed file (the token itself
  // is never quoted); NOT_FOUND when it cannot be read; an empty file is an
  // error too (it would lock everyone out).
  static absl::StatusOr<std::unique_ptr<TokenAuth>> FromFile(const std::filesystem::path& path);
  static absl::StatusOr<std::unique_ptr<TokenAuth>> FromText(absl::string_view text);

  // `authorization` is the metadata value ("Bearer <token>"), empty when
  // absent; `rpc` the method name ("Label").
  absl::Status Check(absl::string_view authorization, absl::string_view rpc) const;

  // Train, CancelJob, DeleteModel, ImportModel.
  static bool NeedsAdmin(absl::string_view rpc);

  size_t size() const { return tokens_.size(); }

 private:
  using Digest = std::array<unsigned char, 32>;
  struct Entry {
    Digest digest;
    Role role;
  };
  TokenAuth() = default;
  std::vector<Entry> tokens_;
};

// The process's authenticator, consulted by every RPC's CallScope; null (the
// default) lets every call through. The Server installs its own at start and
// removes it at shutdown.
void InstallTokenAuth(const TokenAuth* auth);
const TokenAuth* InstalledTokenAuth();

}  // namespace percept::server
