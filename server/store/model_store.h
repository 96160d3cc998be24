// The model store: trained models on disk, TF Serving style, and their
// loaded form in memory.
//
// On disk, under the store root:
//   <name>/<version>/model.pb      serialized v1::Model (source of truth)
//   <name>/<version>/manifest.txt  human-readable summary (manifest.h)
//   <name>/.last_version           highest version ever assigned to name
//   .tmp/                          commits in progress; emptied at start
//   .jobs/                         training job records (JobManager)
// A commit writes into .tmp/<unique>/, fsyncs the files and the directory,
// renames it to <name>/<version> and fsyncs <name>/: a crash at any point
// leaves either no trace of the version or all of it. Versions increase
// monotonically per name and are never reused, even after a delete.
//
// In memory every version is an immutable ModelVersion behind a
// shared_ptr<const>, and the whole catalog is one immutable snapshot swapped
// atomically: a request resolves its model without waiting for a commit, a
// delete or a load, and keeps using its version even if it is deleted
// meanwhile. A version that cannot be read or parsed is FAILED with its
// error; it never hides other versions nor stops the server.
//
// Several processes may share one store (replicas on a shared volume):
// version numbers are allocated under an advisory lock (flock on
// <name>/.lock) from .last_version on disk, so two replicas never publish
// the same version, and Rescan() picks up what the others wrote.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "percept/v1/model.pb.h"
#include "server/kinds/kind.h"
#include "server/store/model_ref.h"

namespace percept::server {

// One stored version as requests see it; never changes once published.
struct ModelVersion {
  v1::ModelInfo info;                             // state READY, LOADING or FAILED (+ error)
  std::shared_ptr<const v1::Model> model;         // READY only
  std::shared_ptr<const kinds::Runtime> runtime;  // READY only
};
using VersionPtr = std::shared_ptr<const ModelVersion>;

class ModelStore {
 public:
  struct Options {
    std::filesystem::path root;
    // Test hook standing in for a crash: runs once a commit's files are
    // durable in .tmp/ and before the rename that publishes them. An error
    // aborts the commit right there, leaving the temporary directory behind.
    std::function<absl::Status()> before_publish;
    // Entries of .tmp/ younger than this survive Open: with a store shared
    // by several replicas they may be another replica's commit in progress.
    // Zero (one server per store): everything left there is removed.
    std::chrono::seconds keep_tmp_younger_than{0};
  };

  // Creates the root if needed, removes what earlier runs left in .tmp/,
  // and lists every stored version as LOADING (a directory scan; nothing is
  // parsed yet). Fails only when the root is unusable.
  static absl::StatusOr<std::unique_ptr<ModelStore>> Open(Options options);

  // Reads and parses every LOADING version, publishing each as READY or
  // FAILED as soon as it is done. Stops early when `cancel` fires.
  void LoadAll(const CancelToken& cancel = {});

  // Brings the catalog in line with the disk when other processes (replicas
  // sharing the store) commit or delete versions: versions that appeared
  // are loaded (LOADING, then READY or FAILED; the previous version serves
  // meanwhile), versions whose directory vanished are dropped. Returns how
  // many versions were added or dropped.
  int Rescan(const CancelToken& cancel = {});

  // The version a request should use: the pinned one, or the latest READY
  // one when key.version is 0. NOT_FOUND: unknown name or version;
  // UNAVAILABLE: still loading; FAILED_PRECONDITION: the version (or every
  // version of the name) failed to load.
  absl::StatusOr<VersionPtr> Resolve(const ModelKey& key) const;

  // For inspection (GetModel): like Resolve, but returns LOADING and FAILED
  // versions too; key.version 0 means the latest READY version, or the
  // newest one when none is ready.
  absl::StatusOr<VersionPtr> Find(const ModelKey& key) const;

  // Sorted by name then version. Without all_versions, one entry per name
  // (as Find with version 0).
  std::vector<VersionPtr> List(bool all_versions) const;

  // Stores `model` durably as the next version of `name` and publishes it.
  // The store sets info.name, version and state; created is set to now when
  // empty. INVALID_ARGUMENT or UNIMPLEMENTED when the model cannot be
  // loaded (unknown kind, missing or inconsistent parameters).
  absl::StatusOr<VersionPtr> Commit(const std::string& name, v1::Model model);

  // Removes one version, or every version when key.version is 0. Returns the
  // versions removed; NOT_FOUND when there was none.
  absl::StatusOr<std::vector<uint64_t>> Delete(const ModelKey& key);

  const std::filesystem::path& root() const { return options_.root; }

 private:
  using Versions = std::map<uint64_t, VersionPtr>;
  using Catalog = std::map<std::string, Versions>;

  explicit ModelStore(Options options);
  absl::Status Scan();
  // Every <name>/<version> directory on disk, and the highest version each
  // name has ever had (.last_version included).
  absl::Status ListDisk(std::map<std::string, std::vector<uint64_t>>* versions,
                        std::map<std::string, uint64_t>* last) const;
  std::shared_ptr<const Catalog> Snapshot() const { return catalog_.load(); }
  // Replaces the catalog by `edit` applied to a copy; callers hold write_mu_.
  void Publish(const std::function<void(Catalog&)>& edit);
  absl::StatusOr<uint64_t> AllocateVersion(const std::string& name);
  absl::Status WriteVersion(const std::string& name, uint64_t version, const v1::Model& model);
  std::filesystem::path TempDir(absl::string_view purpose) const;

  const Options options_;
  std::atomic<std::shared_ptr<const Catalog>> catalog_;
  std::mutex write_mu_;                           // Serializes changes of catalog_ and the disk.
  std::map<std::string, uint64_t> last_version_;  // Guarded by write_mu_.
};

}  // namespace percept::server
