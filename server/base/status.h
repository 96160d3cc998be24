// The one mapping from the project's absl::Status values to gRPC statuses,
// and the boundary that turns exceptions thrown inside core (PCL, OpenCV,
// Eigen, the standard library) into statuses, so that nothing a client sends
// can crash the server.
//
// absl and gRPC share the google.rpc.Code numbering, so the mapping keeps
// code and message. What each code means when the server returns it:
//   INVALID_ARGUMENT     bad input; the message starts with the field,
//                        e.g. "cloud.point_step: ..." or "model.name: ..."
//   NOT_FOUND            unknown model, version, job or file
//   FAILED_PRECONDITION  the model's kind cannot serve the RPC, or the
//                        version failed to load
//   PERMISSION_DENIED    a server path outside the configured data roots
//   RESOURCE_EXHAUSTED   a full queue, an over-size model, a full disk
//   UNAVAILABLE          the model is still loading; the server is stopping
//   CANCELLED            the client cancelled or went away
//   DEADLINE_EXCEEDED    the client's deadline passed
//   UNIMPLEMENTED        a model kind or an RPC that is not implemented yet
//   INTERNAL             a bug, or an exception caught at the boundary
#pragma once

#include <functional>
#include "absl/strings/string_view.h"

#include <grpcpp/support/status.h>

#include "absl/status/status.h"

namespace percept::server {

grpc::Status ToGrpcStatus(const absl::Status& status);

// Runs `fn`; an exception becomes INTERNAL "<what>: <exception text>".
absl::Status CatchExceptions(absl::string_view what, const std::function<absl::Status()>& fn);

// The same code with "<prefix>: " before the message; OK stays OK.
absl::Status Annotate(const absl::Status& status, absl::string_view prefix);

}  // namespace percept::server
