#include "server/uploads/upload_store.h"

#include <openssl/rand.h>

#include <array>
#include <cstdlib>
#include <utility>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace percept::server {
namespace {

std::string RandomId() {
  std::array<unsigned char, 16> bytes{};
  if (RAND_bytes(bytes.data(), static_cast<int>(bytes.size())) != 1) {
    // OpenSSL's generator failing is not recoverable; an id that others
    // could guess would let them read someone else's cloud.
    std::abort();
  }
  return absl::BytesToHexString(
      absl::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace

UploadStore::Reservation& UploadStore::Reservation::operator=(Reservation&& other) noexcept {
  if (this != &other) {
    if (store_ != nullptr) store_->Release(bytes_);
    store_ = std::exchange(other.store_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

UploadStore::Reservation::~Reservation() {
  if (store_ != nullptr) store_->Release(bytes_);
}

UploadStore::UploadStore(Options options) : options_(std::move(options)) {}

absl::StatusOr<UploadStore::Reservation> UploadStore::Reserve(size_t bytes) {
  std::lock_guard lock(mu_);
  SweepLocked(options_.clock());
  if (bytes > options_.memory_bytes - used_) {
    return absl::ResourceExhaustedError(
        absl::StrCat("header.size_bytes: ", bytes, " bytes do not fit in the upload memory (",
                     used_, " of ", options_.memory_bytes,
                     " bytes in use, --upload-memory-mb); retry later or delete uploads"));
  }
  used_ += bytes;
  return Reservation(this, bytes);
}

UploadStore::Entry UploadStore::Put(Reservation reservation, cloud::PointCloud cloud) {
  const auto now = options_.clock();
  Entry entry{.id = RandomId(),
              .cloud = std::make_shared<const cloud::PointCloud>(std::move(cloud)),
              .expires = now + options_.ttl,
              .expires_wall = std::chrono::system_clock::now() + options_.ttl};
  std::lock_guard lock(mu_);
  held_[entry.id] = Held{.entry = entry, .bytes = reservation.bytes_};
  reservation.store_ = nullptr;  // Its bytes now belong to the held cloud.
  return entry;
}

absl::StatusOr<std::shared_ptr<const cloud::PointCloud>> UploadStore::Get(
    const std::string& id) const {
  std::lock_guard lock(mu_);
  const auto it = held_.find(id);
  if (it == held_.end() || it->second.entry.expires <= options_.clock()) {
    return absl::NotFoundError(absl::StrCat("upload_id: no upload '", id,
                                            "' (unknown, deleted or expired; upload again)"));
  }
  return it->second.entry.cloud;
}

bool UploadStore::Delete(const std::string& id) {
  std::lock_guard lock(mu_);
  SweepLocked(options_.clock());
  const auto it = held_.find(id);
  if (it == held_.end()) return false;
  used_ -= it->second.bytes;
  held_.erase(it);
  return true;
}

int UploadStore::Sweep() {
  std::lock_guard lock(mu_);
  return SweepLocked(options_.clock());
}

int UploadStore::SweepLocked(std::chrono::steady_clock::time_point now) {
  int dropped = 0;
  for (auto it = held_.begin(); it != held_.end();) {
    if (it->second.entry.expires > now) {
      ++it;
      continue;
    }
    used_ -= it->second.bytes;
    it = held_.erase(it);
    ++dropped;
  }
  return dropped;
}

void UploadStore::Release(size_t bytes) {
  std::lock_guard lock(mu_);
  used_ -= bytes;
}

size_t UploadStore::bytes_used() const {
  std::lock_guard lock(mu_);
  return used_;
}

int UploadStore::count() const {
  std::lock_guard lock(mu_);
  return static_cast<int>(held_.size());
}

}  // namespace percept::server
