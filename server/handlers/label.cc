#include <algorithm>
#include <chrono>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/cloud/io.h"
#include "core/cloud/proto_convert.h"
#include "core/rgbd/frame.h"
#include "server/base/status.h"
#include "server/handlers/handlers.h"
#include "server/kinds/kind.h"

namespace percept::server::handlers {
namespace {

class Stopwatch {
 public:
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

absl::Status Prefixed(const absl::Status& status, absl::string_view field) {
  if (absl::StartsWith(status.message(), field)) return status;
  return Annotate(status, field);
}

absl::StatusOr<cloud::PointCloud> FromInline(const v1::PointCloud& message,
                                             absl::string_view field) {
  auto cloud = cloud::FromProto(message);
  if (!cloud.ok()) return Prefixed(cloud.status(), field);
  return cloud;
}

absl::StatusOr<cloud::PointCloud> FromPath(const std::string& path, const DataRoots& roots,
                                           absl::string_view field) {
  const std::string path_field = absl::StrCat(field, ".server_path");
  auto resolved = roots.Resolve(path, path_field);
  if (!resolved.ok()) return resolved.status();
  auto cloud = cloud::ReadCloud(resolved->string());
  if (!cloud.ok()) return Annotate(cloud.status(), path_field);
  return cloud;
}

absl::Status NoCloud(absl::string_view field) {
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": no cloud given (set cloud, server_path or upload_id)"));
}

absl::Status CheckPointCount(size_t points, size_t max_points, absl::string_view field) {
  if (max_points == 0 || points <= max_points) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      field, ": ", points, " points exceed the server's limit of ", max_points, " (--max-points)"));
}

// Decodes and checks an inline or server_path cloud.
absl::StatusOr<std::shared_ptr<const cloud::PointCloud>> Decoded(
    absl::StatusOr<cloud::PointCloud> cloud, size_t max_points, absl::string_view field) {
  if (!cloud.ok()) return cloud.status();
  if (auto status = CheckPointCount(cloud->size(), max_points, field); !status.ok()) return status;
  if (auto status = CheckCloud(*cloud, field); !status.ok()) return status;
  return std::make_shared<const cloud::PointCloud>(*std::move(cloud));
}

}  // namespace

absl::Status CheckCloud(const cloud::PointCloud& cloud, absl::string_view field) {
  if (cloud.empty())
    return absl::InvalidArgumentError(absl::StrCat(field, ": the cloud has no points"));
  auto points = cloud::ReadPoints(cloud);
  if (!points.ok()) return Prefixed(points.status(), field);
  if (cloud::FiniteIndices(*points).empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": none of the ", cloud.size(), " points has finite x, y and z"));
  }
  return absl::OkStatus();
}

absl::StatusOr<VersionPtr> ResolveModel(const Services& s, const v1::ModelRef& ref,
                                        CallScope& call) {
  auto key = ParseModelRef(ref, "model");
  if (!key.ok()) return key.status();
  call.set_model(key->ToString());
  auto version = s.store->Resolve(*key);
  if (!version.ok()) return version.status();
  call.set_model(absl::StrCat((*version)->info.name(), ":", (*version)->info.version()));
  return version;
}

absl::StatusOr<std::shared_ptr<const cloud::PointCloud>> ResolveCloud(const Services& s,
                                                                      const v1::CloudSource& source,
                                                                      absl::string_view field) {
  switch (source.source_case()) {
    case v1::CloudSource::kCloud:
      return Decoded(FromInline(source.cloud(), field), s.max_points, field);
    case v1::CloudSource::kServerPath:
      return Decoded(FromPath(source.server_path(), *s.data_roots, field), s.max_points, field);
    case v1::CloudSource::kUploadId: {
      if (s.uploads == nullptr) {
        return absl::FailedPreconditionError(
            absl::StrCat(field, ".upload_id: this server holds no uploads"));
      }
      auto cloud = s.uploads->Get(source.upload_id());
      if (!cloud.ok()) return Annotate(cloud.status(), field);
      return cloud;
    }
    default:
      return NoCloud(field);
  }
}

absl::StatusOr<cloud::PointCloud> ReadCloudSource(const Services& s, const v1::CloudSource& source,
                                                  absl::string_view field) {
  auto cloud = ResolveCloud(s, source, field);
  if (!cloud.ok()) return cloud.status();
  return **cloud;
}

absl::StatusOr<cloud::PointCloud> ReadCloudSource(const v1::CloudSource& source,
                                                  const DataRoots& roots, absl::string_view field) {
  return ReadCloudSource(Services{.data_roots = &roots}, source, field);
}

namespace {

// One Segment per segment id (ascending), with its points and the label of
// its first labeled point (the rgbd kinds label segments uniformly).
void AddSegments(const std::vector<int32_t>& ids, const std::vector<int32_t>& labels,
                 v1::LabelResponse* response) {
  int32_t max_id = -1;
  for (int32_t id : ids) max_id = std::max(max_id, id);
  if (max_id < 0) return;
  std::vector<v1::Segment*> by_id(static_cast<size_t>(max_id) + 1, nullptr);
  std::vector<uint32_t> count(by_id.size(), 0);
  for (int32_t id : ids) {
    if (id >= 0) ++count[id];
  }
  for (size_t id = 0; id < by_id.size(); ++id) {
    if (count[id] == 0) continue;
    by_id[id] = response->add_segments();
    by_id[id]->set_id(static_cast<uint32_t>(id));
    by_id[id]->set_label(-1);
    by_id[id]->mutable_point_indices()->Reserve(static_cast<int>(count[id]));
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < 0) continue;
    v1::Segment* s = by_id[ids[i]];
    s->add_point_indices(static_cast<uint32_t>(i));
    if (s->label() < 0 && labels[i] >= 0) s->set_label(labels[i]);
  }
}

// One image of a LabelRequest as a cv::Mat (copied): rgb8, bgr8, rgba8,
// bgra8, mono8, 16UC1 / mono16 (depth, millimetres) or 32FC1 (depth, metres).
absl::StatusOr<cv::Mat> DecodeImage(const v1::Image& image, const std::string& what) {
  const std::string& e = image.encoding();
  int type = -1;
  if (e == "rgb8" || e == "bgr8") type = CV_8UC3;
  if (e == "rgba8" || e == "bgra8") type = CV_8UC4;
  if (e == "mono8") type = CV_8UC1;
  if (e == "16UC1" || e == "mono16") type = CV_16UC1;
  if (e == "32FC1") type = CV_32FC1;
  if (type < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, ".encoding: '", e, "' (rgb8, bgr8, rgba8, bgra8, mono8, 16UC1, mono16, 32FC1)"));
  }
  const int w = static_cast<int>(image.width()), h = static_cast<int>(image.height());
  if (w <= 0 || h <= 0) return absl::InvalidArgumentError(absl::StrCat(what, ": empty image"));
  const size_t row = static_cast<size_t>(w) * CV_ELEM_SIZE(type);
  const size_t step = image.step() ? image.step() : row;
  if (step < row) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ".step: ", step, " bytes is less than a row of ", row));
  }
  if (image.data().size() < step * (h - 1) + row) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ".data: ", image.data().size(), " bytes for ", w, "x", h, " ", e));
  }
  const cv::Mat wrapped(h, w, type, const_cast<char*>(image.data().data()), step);
  cv::Mat out;
  if (e == "rgb8") {
    cv::cvtColor(wrapped, out, cv::COLOR_RGB2BGR);
  } else if (e == "rgba8") {
    cv::cvtColor(wrapped, out, cv::COLOR_RGBA2BGR);
  } else if (e == "bgra8") {
    cv::cvtColor(wrapped, out, cv::COLOR_BGRA2BGR);
  } else if (e == "mono8") {
    cv::cvtColor(wrapped, out, cv::COLOR_GRAY2BGR);
  } else {
    out = wrapped.clone();
  }
  return out;
}

// The organized cloud (world frame: the depth camera's camera_in_cloud, or
// the optical frame) of one COLOR and one DEPTH image of the same size, with
// the depth image's intrinsics (the colour image's when those are unset).
absl::StatusOr<cloud::PointCloud> CloudFromImages(
    const google::protobuf::RepeatedPtrField<v1::Image>& images) {
  const v1::Image *color = nullptr, *depth = nullptr;
  for (const auto& im : images) {
    const v1::Image** slot = im.role() == v1::Image::COLOR   ? &color
                             : im.role() == v1::Image::DEPTH ? &depth
                                                             : nullptr;
    if (!slot) {
      return absl::InvalidArgumentError(
          absl::StrCat("images: role ", v1::Image::Role_Name(im.role()), " (COLOR and DEPTH)"));
    }
    if (*slot) {
      return absl::InvalidArgumentError(
          absl::StrCat("images: two ", v1::Image::Role_Name(im.role()), " images"));
    }
    *slot = &im;
  }
  if (!color || !depth) {
    return absl::InvalidArgumentError("images: needs one COLOR and one DEPTH image");
  }
  auto c = DecodeImage(*color, "images.color");
  if (!c.ok()) return c.status();
  auto d = DecodeImage(*depth, "images.depth");
  if (!d.ok()) return d.status();
  if (d->type() != CV_16UC1 && d->type() != CV_32FC1) {
    return absl::InvalidArgumentError(absl::StrCat("images.depth.encoding: '", depth->encoding(),
                                                   "' is no depth encoding (16UC1, 32FC1)"));
  }
  if (c->size() != d->size()) {
    return absl::InvalidArgumentError(absl::StrCat("images: colour ", c->cols, "x", c->rows,
                                                   " and depth ", d->cols, "x", d->rows,
                                                   " differ in size"));
  }
  const v1::CameraIntrinsics& k =
      depth->intrinsics().fx() > 0 ? depth->intrinsics() : color->intrinsics();
  if ((k.width() || k.height()) &&
      (static_cast<int>(k.width()) != d->cols || static_cast<int>(k.height()) != d->rows)) {
    return absl::InvalidArgumentError(absl::StrCat("images: intrinsics of ", k.width(), "x",
                                                   k.height(), " for ", d->cols, "x", d->rows,
                                                   " images"));
  }
  rgbd::Intrinsics in;
  in.fx = k.fx(), in.fy = k.fy(), in.cx = k.cx(), in.cy = k.cy();
  const Eigen::Isometry3d pose = depth->has_camera_in_cloud()
                                     ? cloud::FromProto(depth->camera_in_cloud())
                                     : Eigen::Isometry3d::Identity();
  auto frame = rgbd::FrameFromImages(*c, *d, in, pose);
  if (!frame.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("images: ", frame.status().message()));
  }
  return rgbd::FrameToCloud(*frame);
}

}  // namespace

absl::Status Label(const Services& s, const v1::LabelRequest& request, v1::LabelResponse* response,
                   CallScope& call) {
  const Stopwatch total;
  if (!request.options().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("options: unknown option '", request.options().begin()->first, "'"));
  }
  auto version = ResolveModel(s, request.model(), call);
  if (!version.ok()) return version.status();
  const v1::ModelInfo& info = (*version)->info;
  const std::string model = absl::StrCat(info.name(), ":", info.version());
  if (!(*version)->runtime->CanLabel()) {
    return absl::FailedPreconditionError(absl::StrCat("model '", model, "' is of kind ",
                                                      kinds::KindName(info.kind()),
                                                      ", which cannot label points"));
  }
  const bool rgbd_kind = info.kind() == v1::RGBD_MRF || info.kind() == v1::GEOMETRIC;
  if (!request.images().empty() && !rgbd_kind) {
    return absl::InvalidArgumentError(
        absl::StrCat("images: model kind ", kinds::KindName(info.kind()), " takes no images"));
  }

  const Stopwatch decode;
  absl::StatusOr<std::shared_ptr<const cloud::PointCloud>> cloud;
  if (!request.images().empty()) {
    // Colour + depth images with intrinsics: labeled as their organized cloud.
    if (request.cloud().source_case() != v1::CloudSource::SOURCE_NOT_SET) {
      return absl::InvalidArgumentError("images: give either a cloud or images, not both");
    }
    auto from_images = CloudFromImages(request.images());
    if (!from_images.ok()) return from_images.status();
    cloud = std::make_shared<const cloud::PointCloud>(*std::move(from_images));
  } else {
    cloud = ResolveCloud(s, request.cloud(), "cloud");
  }
  if (!cloud.ok()) return cloud.status();
  const double decode_s = decode.Seconds();

  const Stopwatch label;
  auto labeling = (*version)->runtime->Label(**cloud, call.cancel());
  if (!labeling.ok()) return labeling.status();
  if (labeling->labels.size() != (*cloud)->size() ||
      labeling->confidence.size() != (*cloud)->size()) {
    return absl::InternalError(absl::StrCat("model kind ", kinds::KindName(info.kind()),
                                            " returned ", labeling->labels.size(), " labels for ",
                                            (*cloud)->size(), " points"));
  }
  if (!labeling->segments.empty() && labeling->segments.size() != (*cloud)->size()) {
    return absl::InternalError(absl::StrCat("model kind ", kinds::KindName(info.kind()),
                                            " returned ", labeling->segments.size(),
                                            " segment ids for ", (*cloud)->size(), " points"));
  }
  const double label_s = label.Seconds();

  *response->mutable_model() = info;
  *response->mutable_class_names() = info.class_names();
  response->mutable_labels()->Assign(labeling->labels.begin(), labeling->labels.end());
  response->mutable_confidence()->Assign(labeling->confidence.begin(), labeling->confidence.end());
  AddSegments(labeling->segments, labeling->labels, response);
  if (labeling->semantic_map) *response->mutable_semantic_map() = *labeling->semantic_map;
  auto& seconds = *response->mutable_timing()->mutable_seconds();
  seconds["decode"] = decode_s;
  seconds["label"] = label_s;
  seconds["total"] = total.Seconds();
  return absl::OkStatus();
}

}  // namespace percept::server::handlers
