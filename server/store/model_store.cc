#include "server/store/model_store.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <optional>
#include <random>
#include <system_error>
#include <utility>

#include <spdlog/spdlog.h>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/base/durable_file.h"
#include "server/base/status.h"
#include "server/store/manifest.h"

namespace percept::server {
namespace fs = std::filesystem;

namespace {

constexpr char kTmpDir[] = ".tmp";
constexpr char kLastVersionFile[] = ".last_version";
constexpr char kLockFile[] = ".lock";
constexpr char kModelFile[] = "model.pb";
constexpr char kManifestFile[] = "manifest.txt";

std::optional<uint64_t> ParseVersion(absl::string_view text) {
  if (text.empty() || text.size() > 19 || text.front() == '0') return std::nullopt;
  for (char c : text) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(c))) return std::nullopt;
  }
  uint64_t version = 0;
  if (!absl::SimpleAtoi(text, &version)) return std::nullopt;
  return version;
}

VersionPtr Placeholder(const std::string& name, uint64_t version, v1::ModelInfo::State state,
                       std::string error = {}) {
  auto entry = std::make_shared<ModelVersion>();
  entry->info.set_name(name);
  entry->info.set_version(version);
  entry->info.set_state(state);
  entry->info.set_error(std::move(error));
  return entry;
}

// `model` carries the stored info; the entry gets the in-memory fields.
VersionPtr Ready(v1::Model model, std::shared_ptr<const kinds::Runtime> runtime,
                 const std::string& name, uint64_t version, uint64_t size_bytes) {
  auto* info = model.mutable_info();
  info->set_name(name);
  info->set_version(version);
  info->set_state(v1::ModelInfo::READY);
  info->clear_error();
  info->set_size_bytes(size_bytes);
  auto entry = std::make_shared<ModelVersion>();
  entry->info = *info;
  entry->model = std::make_shared<const v1::Model>(std::move(model));
  entry->runtime = std::move(runtime);
  return entry;
}

VersionPtr LoadVersion(const fs::path& dir, const std::string& name, uint64_t version) {
  const auto failed = [&](absl::string_view error) {
    return Placeholder(name, version, v1::ModelInfo::FAILED, std::string(error));
  };
  auto bytes = ReadFileToString(dir / kModelFile);
  if (!bytes.ok()) {
    return failed(absl::IsNotFound(bytes.status()) ? "model.pb is missing"
                                                   : "model.pb cannot be read");
  }
  v1::Model model;
  if (!model.ParseFromString(*bytes)) {
    return failed(absl::StrCat(kModelFile, " (", bytes->size(),
                               " bytes) does not parse as a percept.v1.Model"));
  }
  auto runtime = kinds::LoadRuntime(model);
  if (!runtime.ok()) {
    auto entry = std::make_shared<ModelVersion>();
    entry->info = model.info();
    entry->info.set_name(name);
    entry->info.set_version(version);
    entry->info.set_state(v1::ModelInfo::FAILED);
    entry->info.set_error(std::string(runtime.status().message()));
    entry->info.set_size_bytes(bytes->size());
    return entry;
  }
  return Ready(std::move(model), *std::move(runtime), name, version, bytes->size());
}

// Removes the entries of `tmp` last modified at least `keep` ago (all of
// them when keep is zero); returns how many files and directories went.
absl::StatusOr<uintmax_t> RemoveLeftovers(const fs::path& tmp, std::chrono::seconds keep) {
  std::error_code error;
  if (keep.count() == 0) {
    const auto removed = fs::remove_all(tmp, error);
    if (error) return ErrnoStatus(error.value(), "remove", tmp);
    return removed;
  }
  uintmax_t removed = 0;
  const auto cutoff = fs::file_time_type::clock::now() - keep;
  for (const auto& entry : fs::directory_iterator(tmp, error)) {
    std::error_code ignored;
    if (entry.last_write_time(ignored) <= cutoff) removed += fs::remove_all(entry.path(), ignored);
  }
  return removed;
}

// An exclusive advisory lock on a file, held for the object's lifetime;
// how replicas sharing a store take turns allocating versions.
class FileLock {
 public:
  static absl::StatusOr<FileLock> Acquire(const fs::path& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return ErrnoStatus(errno, "open", path);
    while (::flock(fd, LOCK_EX) != 0) {
      if (errno != EINTR) {
        const int saved = errno;
        ::close(fd);
        return ErrnoStatus(saved, "flock", path);
      }
    }
    return FileLock(fd);
  }
  FileLock(FileLock&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  FileLock& operator=(FileLock&&) = delete;
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);  // Closing releases the lock.
  }

 private:
  explicit FileLock(int fd) : fd_(fd) {}
  int fd_;
};

std::string RandomSuffix() {
  static std::mutex mu;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(mu);
  return absl::StrFormat("%016x", rng());
}

}  // namespace

ModelStore::ModelStore(Options options)
    : options_(std::move(options)), catalog_(std::make_shared<const Catalog>()) {}

absl::StatusOr<std::unique_ptr<ModelStore>> ModelStore::Open(Options options) {
  if (options.root.empty()) return absl::InvalidArgumentError("model store: no directory given");
  if (auto status = CreateDirectoriesDurably(options.root); !status.ok()) return status;
  std::error_code error;
  options.root = fs::canonical(options.root, error);
  if (error || !fs::is_directory(options.root, error)) {
    return absl::InvalidArgumentError(
        absl::StrCat("model store: ", options.root.string(), " is not a directory"));
  }
  const fs::path tmp = options.root / kTmpDir;
  const auto removed = RemoveLeftovers(tmp, options.keep_tmp_younger_than);
  if (!removed.ok()) return removed.status();
  if (*removed > 0)
    spdlog::info("model store: removed {} leftover entries of {}", *removed, tmp.string());
  if (auto status = CreateDirectoriesDurably(tmp); !status.ok()) return status;
  std::unique_ptr<ModelStore> store(new ModelStore(std::move(options)));
  if (auto status = CatchExceptions("model store", [&] { return store->Scan(); }); !status.ok()) {
    return status;
  }
  return store;
}

absl::Status ModelStore::ListDisk(std::map<std::string, std::vector<uint64_t>>* versions,
                                  std::map<std::string, uint64_t>* last) const {
  std::error_code error;
  for (const auto& name_entry : fs::directory_iterator(options_.root, error)) {
    const std::string name = name_entry.path().filename().string();
    if (name.front() == '.' || !name_entry.is_directory()) continue;
    if (!ValidateModelName(name, "name").ok()) {
      spdlog::warn("model store: ignoring {}: not a valid model name", name_entry.path().string());
      continue;
    }
    uint64_t highest = 0;
    if (auto text = ReadFileToString(name_entry.path() / kLastVersionFile); text.ok()) {
      highest = ParseVersion(absl::StripAsciiWhitespace(*text)).value_or(0);
    }
    auto& found = (*versions)[name];
    std::error_code inner;
    for (const auto& version_entry : fs::directory_iterator(name_entry.path(), inner)) {
      const auto version = ParseVersion(version_entry.path().filename().string());
      if (!version || !version_entry.is_directory()) continue;
      found.push_back(*version);
      highest = std::max(highest, *version);
    }
    (*last)[name] = highest;
  }
  if (error) return ErrnoStatus(error.value(), "list", options_.root);
  return absl::OkStatus();
}

absl::Status ModelStore::Scan() {
  std::lock_guard lock(write_mu_);
  std::map<std::string, std::vector<uint64_t>> versions;
  if (auto status = ListDisk(&versions, &last_version_); !status.ok()) return status;
  Catalog catalog;
  for (const auto& [name, list] : versions) {
    for (uint64_t version : list) {
      catalog[name][version] = Placeholder(name, version, v1::ModelInfo::LOADING);
    }
  }
  catalog_.store(std::make_shared<const Catalog>(std::move(catalog)));
  return absl::OkStatus();
}

int ModelStore::Rescan(const CancelToken& cancel) {
  int changes = 0;
  {
    std::lock_guard lock(write_mu_);
    std::map<std::string, std::vector<uint64_t>> on_disk;
    std::map<std::string, uint64_t> last;
    if (auto status = ListDisk(&on_disk, &last); !status.ok()) {
      spdlog::warn("model store: rescan failed: {}", std::string(status.message()));
      return 0;
    }
    for (const auto& [name, highest] : last) {
      last_version_[name] = std::max(last_version_[name], highest);
    }
    Publish([&](Catalog& catalog) {
      for (auto& [name, versions] : catalog) {
        const auto& disk = on_disk[name];
        changes += static_cast<int>(std::erase_if(versions, [&](const auto& item) {
          return std::find(disk.begin(), disk.end(), item.first) == disk.end();
        }));
      }
      for (const auto& [name, list] : on_disk) {
        for (uint64_t version : list) {
          if (catalog[name]
                  .emplace(version, Placeholder(name, version, v1::ModelInfo::LOADING))
                  .second) {
            ++changes;
          }
        }
      }
    });
  }
  if (changes > 0) {
    spdlog::info("model store: rescan found {} changed version(s)", changes);
    LoadAll(cancel);
  }
  return changes;
}

void ModelStore::Publish(const std::function<void(Catalog&)>& edit) {
  auto next = std::make_shared<Catalog>(*catalog_.load());
  edit(*next);
  std::erase_if(*next, [](const auto& item) { return item.second.empty(); });
  catalog_.store(std::move(next));
}

void ModelStore::LoadAll(const CancelToken& cancel) {
  std::vector<std::pair<std::string, uint64_t>> pending;
  for (const auto& [name, versions] : *Snapshot()) {
    for (const auto& [version, entry] : versions) {
      if (entry->info.state() == v1::ModelInfo::LOADING) pending.emplace_back(name, version);
    }
  }
  for (const auto& item : pending) {
    const std::string& name = item.first;
    const uint64_t version = item.second;
    if (cancel.Cancelled()) return;
    VersionPtr loaded = LoadVersion(options_.root / name / std::to_string(version), name, version);
    if (loaded->info.state() == v1::ModelInfo::READY) {
      spdlog::info("model store: loaded {}:{} ({})", name, version,
                   kinds::KindName(loaded->info.kind()));
    } else {
      spdlog::error("model store: {}:{} FAILED: {}", name, version, loaded->info.error());
    }
    std::lock_guard lock(write_mu_);
    Publish([&](Catalog& catalog) {
      auto it = catalog.find(name);
      if (it == catalog.end()) return;
      auto slot = it->second.find(version);
      if (slot != it->second.end() && slot->second->info.state() == v1::ModelInfo::LOADING) {
        slot->second = loaded;
      }
    });
  }
}

absl::StatusOr<VersionPtr> ModelStore::Resolve(const ModelKey& key) const {
  auto found = Find(key);
  if (!found.ok()) return found.status();
  const v1::ModelInfo& info = (*found)->info;
  switch (info.state()) {
    case v1::ModelInfo::READY:
      return found;
    case v1::ModelInfo::LOADING:
      return absl::UnavailableError(
          absl::StrCat("model '", key.ToString(), "' is still loading; retry shortly"));
    default:
      return absl::FailedPreconditionError(absl::StrCat("model '", info.name(), ":", info.version(),
                                                        "' failed to load: ", info.error()));
  }
}

absl::StatusOr<VersionPtr> ModelStore::Find(const ModelKey& key) const {
  const auto catalog = Snapshot();
  const auto it = catalog->find(key.name);
  if (it == catalog->end())
    return absl::NotFoundError(absl::StrCat("model '", key.name, "' not found"));
  const Versions& versions = it->second;
  if (key.version != 0) {
    const auto v = versions.find(key.version);
    if (v == versions.end()) {
      return absl::NotFoundError(
          absl::StrCat("model '", key.name, "' has no version ", key.version));
    }
    return v->second;
  }
  for (auto v = versions.rbegin(); v != versions.rend(); ++v) {
    if (v->second->info.state() == v1::ModelInfo::READY) return v->second;
  }
  for (auto v = versions.rbegin(); v != versions.rend(); ++v) {
    if (v->second->info.state() == v1::ModelInfo::LOADING) return v->second;
  }
  return versions.rbegin()->second;
}

std::vector<VersionPtr> ModelStore::List(bool all_versions) const {
  std::vector<VersionPtr> result;
  for (const auto& [name, versions] : *Snapshot()) {
    if (!all_versions) {
      result.push_back(*Find({name, 0}));
      continue;
    }
    for (const auto& [version, entry] : versions) result.push_back(entry);
  }
  return result;
}

absl::StatusOr<uint64_t> ModelStore::AllocateVersion(const std::string& name) {
  std::lock_guard lock(write_mu_);
  const fs::path dir = options_.root / name;
  if (auto status = CreateDirectoriesDurably(dir); !status.ok()) return status;
  auto lock_file = FileLock::Acquire(dir / kLockFile);
  if (!lock_file.ok()) return lock_file.status();
  uint64_t on_disk = 0;  // Another replica may have allocated since.
  if (auto text = ReadFileToString(dir / kLastVersionFile); text.ok()) {
    on_disk = ParseVersion(absl::StripAsciiWhitespace(*text)).value_or(0);
  }
  const uint64_t version = std::max(last_version_[name], on_disk) + 1;
  if (auto status = ReplaceFileAtomically(dir / kLastVersionFile, std::to_string(version) + "\n");
      !status.ok()) {
    return status;
  }
  last_version_[name] = version;
  return version;
}

fs::path ModelStore::TempDir(absl::string_view purpose) const {
  return options_.root / kTmpDir / absl::StrCat(purpose, "-", RandomSuffix());
}

absl::Status ModelStore::WriteVersion(const std::string& name, uint64_t version,
                                      const v1::Model& model) {
  const fs::path tmp = TempDir(absl::StrCat(name, "-", version));
  const auto written = [&]() -> absl::Status {
    if (::mkdir(tmp.c_str(), 0755) != 0) return ErrnoStatus(errno, "mkdir", tmp);
    if (auto s = WriteFileSynced(tmp / kModelFile, model.SerializeAsString()); !s.ok()) return s;
    if (auto s = WriteFileSynced(tmp / kManifestFile, FormatManifest(model)); !s.ok()) return s;
    if (auto s = SyncDirectory(tmp); !s.ok()) return s;
    return SyncDirectory(tmp.parent_path());
  }();
  if (!written.ok()) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    return written;
  }
  if (options_.before_publish) {
    if (auto status = options_.before_publish(); !status.ok()) return status;
  }
  return RenameDurably(tmp, options_.root / name / std::to_string(version));
}

absl::StatusOr<VersionPtr> ModelStore::Commit(const std::string& name, v1::Model model) {
  if (auto status = ValidateModelName(name, "name"); !status.ok()) return status;
  auto runtime = kinds::LoadRuntime(model);
  if (!runtime.ok()) return runtime.status();
  auto version = AllocateVersion(name);
  if (!version.ok()) return version.status();
  auto* info = model.mutable_info();
  info->set_name(name);
  info->set_version(*version);
  info->clear_state();
  info->clear_error();
  info->clear_size_bytes();
  if (!info->has_created())
    *info->mutable_created() = google::protobuf::util::TimeUtil::GetCurrentTime();
  if (auto status = WriteVersion(name, *version, model); !status.ok()) return status;
  const uint64_t size = model.ByteSizeLong();
  VersionPtr entry = Ready(std::move(model), *std::move(runtime), name, *version, size);
  std::lock_guard lock(write_mu_);
  Publish([&](Catalog& catalog) { catalog[name][*version] = entry; });
  spdlog::info("model store: committed {}:{} ({} bytes)", name, *version, size);
  return entry;
}

absl::StatusOr<std::vector<uint64_t>> ModelStore::Delete(const ModelKey& key) {
  std::lock_guard lock(write_mu_);
  const auto catalog = Snapshot();
  const auto it = catalog->find(key.name);
  if (it == catalog->end())
    return absl::NotFoundError(absl::StrCat("model '", key.name, "' not found"));
  std::vector<uint64_t> targets;
  for (const auto& [version, entry] : it->second) {
    if (key.version == 0 || key.version == version) targets.push_back(version);
  }
  if (targets.empty()) {
    return absl::NotFoundError(absl::StrCat("model '", key.name, "' has no version ", key.version));
  }
  std::vector<uint64_t> deleted;
  absl::Status status;
  for (uint64_t version : targets) {
    const fs::path dir = options_.root / key.name / std::to_string(version);
    const fs::path trash = TempDir(absl::StrCat("deleted-", key.name, "-", version));
    status = RenameDurably(dir, trash);
    if (!status.ok() && !absl::IsNotFound(status)) break;
    status = absl::OkStatus();
    std::error_code ignored;
    fs::remove_all(trash, ignored);
    deleted.push_back(version);
  }
  Publish([&](Catalog& next) {
    for (uint64_t version : deleted) next[key.name].erase(version);
  });
  if (!status.ok()) return status;
  spdlog::info("model store: deleted {} version(s) of {}", deleted.size(), key.name);
  return deleted;
}

}  // namespace percept::server
