// UploadCloud and DeleteUpload: clouds streamed in chunks into the upload
// store (server/uploads/upload_store.h).
#include <algorithm>
#include <chrono>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "core/cloud/proto_convert.h"
#include "google/protobuf/util/time_util.h"
#include "server/base/sha256.h"
#include "server/base/status.h"
#include "server/handlers/handlers.h"

namespace percept::server::handlers {
namespace {

absl::Status CheckDigest(const std::string& sha256) {
  const bool hex = sha256.size() == 64 && std::all_of(sha256.begin(), sha256.end(), [](char c) {
                     return absl::ascii_isxdigit(static_cast<unsigned char>(c));
                   });
  if (hex) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("header.sha256: expected 64 hex digits, got '", sha256.substr(0, 80), "'"));
}

// The cloud of a header with its data still missing: the layout checked by
// cloud::FromProto (fields, strides, overflow) and size_bytes matched to
// height * row_step.
absl::StatusOr<cloud::PointCloud> LayoutOf(const v1::CloudHeader& header, size_t max_points) {
  const v1::PointCloud& layout = header.layout();
  if (!layout.data().empty()) {
    return absl::InvalidArgumentError("header.layout.data: must be empty (data follows in chunks)");
  }
  if (auto status = CheckDigest(header.sha256()); !status.ok()) return status;
  // FromProto checks a layout against its data; with no rows the two agree,
  // so the fields and strides are checked first and the rows put back after.
  v1::PointCloud rowless = layout;
  rowless.set_height(0);
  rowless.set_width(0);
  auto cloud = cloud::FromProto(rowless);
  if (!cloud.ok()) return Annotate(cloud.status(), "header.layout");
  cloud->height = layout.height();
  cloud->width = layout.width();
  const uint64_t points = static_cast<uint64_t>(layout.height()) * layout.width();
  if (points == 0) return absl::InvalidArgumentError("header.layout: the cloud has no points");
  if (points > max_points) {
    return absl::InvalidArgumentError(absl::StrCat("header.layout: ", points,
                                                   " points exceed the server's limit of ",
                                                   max_points, " (--max-points)"));
  }
  uint64_t total = 0;
  if (__builtin_mul_overflow(static_cast<uint64_t>(layout.height()), layout.row_step(), &total) ||
      total != header.size_bytes()) {
    return absl::InvalidArgumentError(absl::StrCat("header.size_bytes: ", header.size_bytes(),
                                                   " but height * row_step is ", layout.height(),
                                                   " * ", layout.row_step()));
  }
  if (static_cast<uint64_t>(layout.width()) * layout.point_step() > layout.row_step()) {
    return absl::InvalidArgumentError(
        absl::StrCat("header.layout.row_step: ", layout.row_step(), " is smaller than width * ",
                     "point_step (", layout.width(), " * ", layout.point_step(), ")"));
  }
  return cloud;
}

// Reads are sequential, so the reactor needs no lock. The data goes
// straight into the cloud's buffer, reserved at its full size up front.
class UploadReactor final : public grpc::ServerReadReactor<v1::CloudChunk> {
 public:
  UploadReactor(const Services& s, grpc::CallbackServerContext* context, v1::Upload* response)
      : s_(s), scope_(context, "UploadCloud"), response_(response) {
    if (!scope_.Authorize().ok()) {
      Finish(scope_.Finish(scope_.Authorize()));
      return;
    }
    StartRead(&chunk_);
  }

  void OnReadDone(bool ok) override {
    absl::Status status = ok ? Take() : Complete();
    if (!status.ok() || !ok) {
      Finish(scope_.Finish(status));
      return;
    }
    StartRead(&chunk_);
  }

  void OnCancel() override { scope_.Cancel(); }
  void OnDone() override { delete this; }

 private:
  absl::Status Take() {
    if (scope_.cancel().Cancelled()) return scope_.CancelledStatus();
    if (!started_) {
      started_ = true;
      if (!chunk_.has_header()) {
        return absl::InvalidArgumentError("header: the first chunk must carry the header");
      }
      if (auto status = Begin(chunk_.header()); !status.ok()) return status;
    } else if (chunk_.has_header()) {
      return absl::InvalidArgumentError("header: only the first chunk carries the header");
    }
    const std::string& data = chunk_.data();
    if (data.size() > expected_ - cloud_.data.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("data: more than header.size_bytes (", expected_, ") bytes were sent"));
    }
    cloud_.data.insert(cloud_.data.end(), data.begin(), data.end());
    digest_.Update(data);
    return absl::OkStatus();
  }

  absl::Status Begin(const v1::CloudHeader& header) {
    auto layout = LayoutOf(header, s_.max_points);
    if (!layout.ok()) return layout.status();
    auto reservation = s_.uploads->Reserve(header.size_bytes());
    if (!reservation.ok()) return reservation.status();
    reservation_ = *std::move(reservation);
    cloud_ = *std::move(layout);
    expected_ = header.size_bytes();
    sha256_ = absl::AsciiStrToLower(header.sha256());
    cloud_.data.reserve(expected_);
    return absl::OkStatus();
  }

  absl::Status Complete() {
    if (scope_.cancel().Cancelled()) return scope_.CancelledStatus();
    if (!started_) return absl::InvalidArgumentError("header: the stream sent no chunk");
    if (cloud_.data.size() != expected_) {
      return absl::InvalidArgumentError(absl::StrCat(
          "data: received ", cloud_.data.size(), " of header.size_bytes ", expected_, " bytes"));
    }
    if (const std::string got = digest_.HexDigest(); got != sha256_) {
      return absl::InvalidArgumentError(
          absl::StrCat("header.sha256: the data received hashes to ", got, ", not ", sha256_));
    }
    if (auto status = CheckCloud(cloud_, "cloud"); !status.ok()) return status;
    const size_t points = cloud_.size();
    const UploadStore::Entry entry = s_.uploads->Put(std::move(reservation_), std::move(cloud_));
    scope_.set_model(entry.id);
    response_->set_upload_id(entry.id);
    response_->set_size_bytes(expected_);
    response_->set_points(points);
    *response_->mutable_expires() = google::protobuf::util::TimeUtil::TimeTToTimestamp(
        std::chrono::system_clock::to_time_t(entry.expires_wall));
    return absl::OkStatus();
  }

  const Services& s_;
  CallScope scope_;
  v1::Upload* const response_;
  v1::CloudChunk chunk_;
  bool started_ = false;
  UploadStore::Reservation reservation_;
  cloud::PointCloud cloud_;
  size_t expected_ = 0;
  std::string sha256_;
  Sha256 digest_;
};

}  // namespace

grpc::ServerReadReactor<v1::CloudChunk>* UploadCloud(const Services& s,
                                                     grpc::CallbackServerContext* context,
                                                     v1::Upload* response) {
  return new UploadReactor(s, context, response);
}

absl::Status DeleteUpload(const Services& s, const v1::DeleteUploadRequest& request) {
  if (request.upload_id().empty()) return absl::InvalidArgumentError("upload_id: empty");
  if (!s.uploads->Delete(request.upload_id())) {
    return absl::NotFoundError(absl::StrCat("upload_id: no upload '",
                                            request.upload_id().substr(0, 64),
                                            "' (unknown, deleted or expired)"));
  }
  return absl::OkStatus();
}

}  // namespace percept::server::handlers
