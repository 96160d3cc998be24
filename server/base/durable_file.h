// Crash-safe file writing for the model store and the job records. A file
// reaches its final name only by rename(2) after its bytes are fsynced, and
// the directory holding it is fsynced after the rename, so a reader (or a
// restarted server) sees the old content or the new, never a part.
// Errors name the path; a full disk or quota is RESOURCE_EXHAUSTED.
#pragma once

#include <filesystem>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace percept::server {

// Creates or truncates `path`, writes `bytes` and fsyncs the file (not its
// directory).
absl::Status WriteFileSynced(const std::filesystem::path& path, absl::string_view bytes);

// Replaces `path` atomically: writes "<path>.tmp", fsyncs, renames, fsyncs
// the parent directory.
absl::Status ReplaceFileAtomically(const std::filesystem::path& path, absl::string_view bytes);

absl::Status SyncDirectory(const std::filesystem::path& dir);

// rename(2) then fsync of both parent directories.
absl::Status RenameDurably(const std::filesystem::path& from, const std::filesystem::path& to);

// Creates `dir` (and missing parents), fsyncing the parent of each created
// directory.
absl::Status CreateDirectoriesDurably(const std::filesystem::path& dir);

absl::StatusOr<std::string> ReadFileToString(const std::filesystem::path& path);

// A status for errno `err` of operation `what` on `path`.
absl::Status ErrnoStatus(int err, absl::string_view what, const std::filesystem::path& path);

}  // namespace percept::server
