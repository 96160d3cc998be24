// Transport security of perceptd's gRPC port: plaintext, TLS, or mutual TLS.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/security/server_credentials.h>

#include "absl/status/statusor.h"

namespace percept::server {

struct TlsFiles {
  std::string cert = "";  // PEM certificate chain of the server; empty: plaintext.
  std::string key = "";   // PEM private key of `cert`.
  // PEM CA bundle; set: clients must present a certificate it signed (mTLS).
  std::string client_ca = "";
};

// InsecureServerCredentials without cert; TLS 1.2+ with it. INVALID_ARGUMENT
// when only one of cert and key is given or client_ca comes without them;
// NOT_FOUND naming the flag when a file cannot be read. Never logs key
// material.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const TlsFiles& files);

}  // namespace percept::server
