// Internal to core/cloud: sanity checks of PCD and PLY headers against the
// file size, run before PCL parses a file. PCL trusts headers: a PCD without
// FIELDS crashes its reader, and a header promising billions of points makes
// it allocate them before noticing the file is short. These checks make such
// files an INVALID_ARGUMENT instead.
#pragma once

#include <string>

#include "absl/status/status.h"

namespace percept::cloud::internal {

absl::Status CheckPcdHeader(const std::string& path);
absl::Status CheckPlyHeader(const std::string& path);

}  // namespace percept::cloud::internal
