#include "server/base/durable_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"

namespace percept::server {
namespace fs = std::filesystem;

namespace {

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  int Release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

absl::Status WriteAll(int fd, absl::string_view bytes, const fs::path& path) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return ErrnoStatus(errno, "write", path);
    }
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ErrnoStatus(int err, absl::string_view what, const fs::path& path) {
  const std::string message = absl::StrCat(what, " ", path.string(), ": ", std::strerror(err));
  switch (err) {
    case ENOSPC:
    case EDQUOT:
      return absl::ResourceExhaustedError(message);
    case ENOENT:
      return absl::NotFoundError(message);
    case EACCES:
    case EPERM:
    case EROFS:
      return absl::PermissionDeniedError(message);
    default:
      return absl::InternalError(message);
  }
}

absl::Status WriteFileSynced(const fs::path& path, absl::string_view bytes) {
  Fd fd(::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (fd.get() < 0) return ErrnoStatus(errno, "open", path);
  if (auto status = WriteAll(fd.get(), bytes, path); !status.ok()) return status;
  if (::fsync(fd.get()) != 0) return ErrnoStatus(errno, "fsync", path);
  if (::close(fd.Release()) != 0) return ErrnoStatus(errno, "close", path);
  return absl::OkStatus();
}

absl::Status SyncDirectory(const fs::path& dir) {
  Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0) return ErrnoStatus(errno, "open", dir);
  if (::fsync(fd.get()) != 0) return ErrnoStatus(errno, "fsync", dir);
  return absl::OkStatus();
}

absl::Status RenameDurably(const fs::path& from, const fs::path& to) {
  if (::rename(from.c_str(), to.c_str()) != 0)
    return ErrnoStatus(errno, "rename to " + to.string(), from);
  if (auto status = SyncDirectory(to.parent_path()); !status.ok()) return status;
  if (from.parent_path() == to.parent_path()) return absl::OkStatus();
  return SyncDirectory(from.parent_path());
}

absl::Status ReplaceFileAtomically(const fs::path& path, absl::string_view bytes) {
  fs::path tmp = path;
  tmp += ".tmp";
  if (auto status = WriteFileSynced(tmp, bytes); !status.ok()) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return status;
  }
  return RenameDurably(tmp, path);
}

absl::Status CreateDirectoriesDurably(const fs::path& dir) {
  std::vector<fs::path> missing;
  std::error_code error;
  for (fs::path p = dir; !p.empty() && !fs::exists(p, error); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (::mkdir(it->c_str(), 0755) != 0 && errno != EEXIST) return ErrnoStatus(errno, "mkdir", *it);
    const fs::path parent = it->parent_path().empty() ? fs::path(".") : it->parent_path();
    if (auto status = SyncDirectory(parent); !status.ok()) return status;
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReadFileToString(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return ErrnoStatus(errno == 0 ? ENOENT : errno, "open", path);
  std::ostringstream out;
  out << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat("read ", path.string(), " failed"));
  return std::move(out).str();
}

}  // namespace percept::server
