#include <algorithm>
#include <string>

#include "absl/strings/str_cat.h"
#include "server/base/status.h"
#include "server/handlers/handlers.h"

namespace percept::server::handlers {
namespace {

// Streams one serialized model; the first chunk carries its info. Writes
// are sequential (one in flight), so the reactor needs no lock.
class ExportReactor final : public grpc::ServerWriteReactor<v1::ModelChunk> {
 public:
  ExportReactor(const Services& s, grpc::CallbackServerContext* context, const v1::ModelRef& ref)
      : scope_(context, "ExportModel") {
    if (!scope_.Authorize().ok()) {
      Finish(scope_.Finish(scope_.Authorize()));
      return;
    }
    auto key = ParseModelRef(ref, "");
    if (!key.ok()) {
      Finish(scope_.Finish(key.status()));
      return;
    }
    scope_.set_model(key->ToString());
    auto version = s.store->Resolve(*key);
    if (!version.ok()) {
      Finish(scope_.Finish(version.status()));
      return;
    }
    version_ = *std::move(version);
    bytes_ = version_->model->SerializeAsString();
    *chunk_.mutable_info() = version_->info;
    WriteNext();
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      Finish(scope_.Finish(absl::CancelledError("ExportModel: the client went away")));
      return;
    }
    chunk_.clear_info();
    WriteNext();
  }

  void OnDone() override { delete this; }

 private:
  void WriteNext() {
    if (offset_ >= bytes_.size()) {
      Finish(scope_.Finish(absl::OkStatus()));
      return;
    }
    const size_t size = std::min(kModelChunkBytes, bytes_.size() - offset_);
    chunk_.set_data(bytes_.substr(offset_, size));
    offset_ += size;
    StartWrite(&chunk_);
  }

  CallScope scope_;
  VersionPtr version_;
  std::string bytes_;
  size_t offset_ = 0;
  v1::ModelChunk chunk_;
};

// Collects the chunks (reads are sequential), then parses and commits on
// the io pool.
class ImportReactor final : public grpc::ServerReadReactor<v1::ModelChunk> {
 public:
  ImportReactor(const Services& s, grpc::CallbackServerContext* context, v1::ModelInfo* response)
      : services_(s), scope_(context, "ImportModel"), response_(response) {
    if (!scope_.Authorize().ok()) {
      Finish(scope_.Finish(scope_.Authorize()));
      return;
    }
    StartRead(&chunk_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      Commit();
      return;
    }
    if (first_) {
      first_ = false;
      name_ = chunk_.info().name();
      scope_.set_model(name_);
      if (auto status = ValidateModelName(name_, "info.name"); !status.ok()) {
        Finish(scope_.Finish(status));
        return;
      }
    }
    if (bytes_.size() + chunk_.data().size() > services_.max_model_bytes) {
      Finish(scope_.Finish(absl::ResourceExhaustedError(
          absl::StrCat("data: the model exceeds the server's limit of ",
                       services_.max_model_bytes >> 20, " MiB (--max-model-mb)"))));
      return;
    }
    bytes_.append(chunk_.data());
    StartRead(&chunk_);
  }

  void OnCancel() override { scope_.Cancel(); }
  void OnDone() override { delete this; }

 private:
  void Commit() {
    if (scope_.cancel().Cancelled()) {
      Finish(scope_.Finish(scope_.CancelledStatus()));
      return;
    }
    if (first_) {
      Finish(scope_.Finish(absl::InvalidArgumentError("info.name: the stream sent no chunk")));
      return;
    }
    const bool queued = services_.io->TrySubmit([this] {
      const absl::Status status = CatchExceptions("ImportModel", [this] { return Store(); });
      Finish(scope_.Finish(status));
    });
    if (!queued) {
      Finish(scope_.Finish(absl::ResourceExhaustedError("server busy: the io queue is full")));
    }
  }

  absl::Status Store() {
    v1::Model model;
    if (bytes_.empty() || !model.ParseFromString(bytes_)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "data: the ", bytes_.size(), " bytes received are not a serialized percept.v1.Model"));
    }
    bytes_.clear();
    auto version = services_.store->Commit(name_, std::move(model));
    if (!version.ok()) return version.status();
    scope_.set_model(absl::StrCat(name_, ":", (*version)->info.version()));
    *response_ = (*version)->info;
    return absl::OkStatus();
  }

  const Services& services_;
  CallScope scope_;
  v1::ModelInfo* const response_;
  v1::ModelChunk chunk_;
  bool first_ = true;
  std::string name_;
  std::string bytes_;
};

}  // namespace

grpc::ServerWriteReactor<v1::ModelChunk>* ExportModel(const Services& s,
                                                      grpc::CallbackServerContext* context,
                                                      const v1::ModelRef& request) {
  return new ExportReactor(s, context, request);
}

grpc::ServerReadReactor<v1::ModelChunk>* ImportModel(const Services& s,
                                                     grpc::CallbackServerContext* context,
                                                     v1::ModelInfo* response) {
  return new ImportReactor(s, context, response);
}

}  // namespace percept::server::handlers
