// Clouds uploaded by streaming (UploadCloud), held in memory until their
// time-to-live ends so that perception RPCs can name them by id
// (CloudSource.upload_id) instead of sending them inline.
//
// Memory is bounded: an upload reserves its full size (header.size_bytes)
// before its first data byte arrives, and the sum of reservations and held
// clouds never exceeds Options::memory_bytes; beyond it Reserve answers
// RESOURCE_EXHAUSTED at once. Expired clouds are dropped by Sweep() (the
// server calls it every second) and by every Reserve; a request that already
// resolved a cloud keeps it alive until it finishes, so for a moment the
// resident memory can exceed the cap by the clouds in use.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "core/cloud/point_cloud.h"

namespace percept::server {

class UploadStore {
 public:
  using Clock = std::function<std::chrono::steady_clock::time_point()>;
  struct Options {
    size_t memory_bytes = size_t{1} << 30;         // Cap on held + reserved bytes (default 1 GiB).
    std::chrono::seconds ttl{600};                 // Lifetime of a completed upload.
    Clock clock = std::chrono::steady_clock::now;  // Test hook.
  };

  // Bytes set aside for one upload in progress; given back when destroyed
  // unless Put moved them to the stored cloud.
  class Reservation {
   public:
    Reservation() = default;
    Reservation(Reservation&& other) noexcept { *this = std::move(other); }
    Reservation& operator=(Reservation&& other) noexcept;
    ~Reservation();
    size_t bytes() const { return bytes_; }

   private:
    friend class UploadStore;
    Reservation(UploadStore* store, size_t bytes) : store_(store), bytes_(bytes) {}
    UploadStore* store_ = nullptr;
    size_t bytes_ = 0;
  };

  struct Entry {
    std::string id;
    std::shared_ptr<const cloud::PointCloud> cloud;
    std::chrono::steady_clock::time_point expires;
    std::chrono::system_clock::time_point expires_wall;  // The same instant, for clients.
  };

  explicit UploadStore(Options options);
  UploadStore(const UploadStore&) = delete;
  UploadStore& operator=(const UploadStore&) = delete;

  // RESOURCE_EXHAUSTED naming the cap when `bytes` do not fit.
  absl::StatusOr<Reservation> Reserve(size_t bytes);

  // Stores a complete, validated cloud under a fresh random id; the
  // reservation's bytes now account for it.
  Entry Put(Reservation reservation, cloud::PointCloud cloud);

  // NOT_FOUND for an unknown or expired id (the message says which field).
  absl::StatusOr<std::shared_ptr<const cloud::PointCloud>> Get(const std::string& id) const;

  // False when the id was unknown or had expired.
  bool Delete(const std::string& id);

  // Drops expired uploads; returns how many.
  int Sweep();

  size_t bytes_used() const;  // Held + reserved.
  int count() const;          // Held uploads.
  size_t capacity() const { return options_.memory_bytes; }

 private:
  struct Held {
    Entry entry;
    size_t bytes = 0;
  };
  void Release(size_t bytes);
  int SweepLocked(std::chrono::steady_clock::time_point now);

  const Options options_;
  mutable std::mutex mu_;
  size_t used_ = 0;  // Guarded by mu_.
  std::map<std::string, Held> held_;
};

}  // namespace percept::server
