// Categorize: the objects on a table and their category posteriors (bln
// paper), by a BLN model. The colour and thermal images are optional;
// without them an organized cloud's own rgb and a `temperature` field are
// used where present.
#include <chrono>
#include <map>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "core/tabletop/categorizer.h"
#include "server/handlers/handlers.h"
#include "server/kinds/kind.h"

namespace percept::server::handlers {
namespace {

double Since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Eigen::Isometry3d ToIsometry(const v1::Pose& pose) {
  const auto& q = pose.orientation();
  Eigen::Quaterniond r(q.w(), q.x(), q.y(), q.z());
  if (r.coeffs().squaredNorm() == 0) r = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r.normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position().x(), pose.position().y(), pose.position().z());
  return t;
}

// Bytes per pixel of an encoding and the OpenCV type it is read as.
absl::Status Encoding(const std::string& encoding, bool thermal, int* bytes, int* type) {
  if (thermal) {
    if (encoding == "32FC1") return *bytes = 4, *type = CV_32FC1, absl::OkStatus();
    if (encoding == "16UC1" || encoding == "mono16")
      return *bytes = 2, *type = CV_16UC1, absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat("encoding '", encoding,
                                                   "': a thermal image is 32FC1 (kelvin) or 16UC1 "
                                                   "(centi-kelvin)"));
  }
  if (encoding == "rgb8" || encoding == "bgr8")
    return *bytes = 3, *type = CV_8UC3, absl::OkStatus();
  if (encoding == "rgba8") return *bytes = 4, *type = CV_8UC4, absl::OkStatus();
  if (encoding == "mono8") return *bytes = 1, *type = CV_8UC1, absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("encoding '", encoding, "': a colour image is rgb8, bgr8, rgba8 or mono8"));
}

absl::StatusOr<tabletop::CameraImage> ToCameraImage(const v1::Image& image, bool thermal) {
  int bytes = 0, type = 0;
  if (auto s = Encoding(image.encoding(), thermal, &bytes, &type); !s.ok()) return s;
  const uint64_t width = image.width(), height = image.height();
  if (width == 0 || height == 0) return absl::InvalidArgumentError("width, height: must be > 0");
  const uint64_t step = image.step() ? image.step() : width * bytes;
  if (step < width * bytes)
    return absl::InvalidArgumentError(absl::StrCat("step: ", step, " < width * ", bytes));
  if (image.data().size() != step * height) {
    return absl::InvalidArgumentError(absl::StrCat(
        "data: ", image.data().size(), " bytes, expected step * height = ", step * height));
  }
  const auto& k = image.intrinsics();
  if (k.width() != image.width() || k.height() != image.height()) {
    return absl::InvalidArgumentError(absl::StrCat("intrinsics: calibrated for ", k.width(), "x",
                                                   k.height(), " but the image is ", width, "x",
                                                   height));
  }
  if (!(k.fx() > 0 && k.fy() > 0))
    return absl::InvalidArgumentError("intrinsics: fx, fy must be > 0");
  const cv::Mat raw(static_cast<int>(height), static_cast<int>(width), type,
                    const_cast<char*>(image.data().data()), step);
  tabletop::CameraImage out;
  if (thermal) {
    raw.convertTo(out.image, CV_32FC1, type == CV_16UC1 ? 0.01 : 1.0);
  } else if (type == CV_8UC4) {
    cv::cvtColor(raw, out.image, cv::COLOR_RGBA2BGR);
  } else if (type == CV_8UC1) {
    cv::cvtColor(raw, out.image, cv::COLOR_GRAY2BGR);
  } else if (image.encoding() == "rgb8") {
    cv::cvtColor(raw, out.image, cv::COLOR_RGB2BGR);
  } else {
    out.image = raw.clone();
  }
  out.fx = k.fx();
  out.fy = k.fy();
  out.cx = k.cx();
  out.cy = k.cy();
  out.camera_in_cloud = ToIsometry(image.camera_in_cloud());
  return out;
}

absl::StatusOr<tabletop::SceneImages> ToImages(
    const google::protobuf::RepeatedPtrField<v1::Image>& images) {
  tabletop::SceneImages out;
  for (int i = 0; i < images.size(); ++i) {
    const std::string field = absl::StrCat("images[", i, "]");
    const auto role = images[i].role();
    if (role != v1::Image::COLOR && role != v1::Image::THERMAL) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".role: Categorize takes COLOR and THERMAL images"));
    }
    auto& slot = role == v1::Image::COLOR ? out.color : out.thermal;
    if (slot)
      return absl::InvalidArgumentError(absl::StrCat(field, ": a second image of its role"));
    auto image = ToCameraImage(images[i], role == v1::Image::THERMAL);
    if (!image.ok())
      return absl::InvalidArgumentError(absl::StrCat(field, ".", image.status().message()));
    slot = *std::move(image);
  }
  return out;
}

void SetBox(const cloud::Points& points, const tabletop::ObjectCandidate& object,
            const tabletop::Segmentation& seg, v1::Box* box) {
  Eigen::Matrix3f axes;
  axes.col(2) = seg.normal;
  axes.col(0) = seg.normal.unitOrthogonal();
  axes.col(1) = seg.normal.cross(axes.col(0));
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (uint32_t i : object.indices) {
    const Eigen::Vector3f local = axes.transpose() * points[i];
    lo = lo.cwiseMin(local);
    hi = hi.cwiseMax(local);
  }
  const Eigen::Vector3f centre = axes * ((lo + hi) / 2), half = (hi - lo) / 2;
  box->mutable_center()->set_x(centre.x());
  box->mutable_center()->set_y(centre.y());
  box->mutable_center()->set_z(centre.z());
  box->mutable_half_extents()->set_x(half.x());
  box->mutable_half_extents()->set_y(half.y());
  box->mutable_half_extents()->set_z(half.z());
  const Eigen::Quaternionf q(axes);
  box->mutable_orientation()->set_x(q.x());
  box->mutable_orientation()->set_y(q.y());
  box->mutable_orientation()->set_z(q.z());
  box->mutable_orientation()->set_w(q.w());
}

void Fill(const cloud::Points& points, const tabletop::Categorizer& categorizer,
          const tabletop::SceneResult& result, v1::CategorizeResponse* response) {
  const auto& seg = result.segmentation;
  auto* plane = response->mutable_table();
  plane->mutable_normal()->set_x(seg.normal.x());
  plane->mutable_normal()->set_y(seg.normal.y());
  plane->mutable_normal()->set_z(seg.normal.z());
  plane->set_d(seg.d);
  response->mutable_table_indices()->Assign(seg.table_indices.begin(), seg.table_indices.end());
  for (size_t k = 0; k < result.objects.size(); ++k) {
    const auto& o = result.objects[k];
    auto* out = response->add_objects();
    out->set_id(static_cast<uint32_t>(k));
    out->mutable_point_indices()->Assign(o.candidate->indices.begin(), o.candidate->indices.end());
    SetBox(points, *o.candidate, seg, out->mutable_box());
    out->set_category(categorizer.classes()[o.category]);
    std::vector<int> order(o.posterior.size());
    for (size_t c = 0; c < order.size(); ++c) order[c] = static_cast<int>(c);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return o.posterior[a] > o.posterior[b]; });
    for (int c : order) {
      auto* p = out->add_posterior();
      p->set_category(categorizer.classes()[c]);
      p->set_probability(o.posterior[c]);
    }
    for (const auto& [key, value] : o.evidence) (*out->mutable_evidence())[key] = value;
  }
}

}  // namespace

absl::Status Categorize(const Services& s, const v1::CategorizeRequest& request,
                        v1::CategorizeResponse* response, CallScope& call) {
  const auto start = std::chrono::steady_clock::now();
  auto version = ResolveModel(s, request.model(), call);
  if (!version.ok()) return version.status();
  const v1::ModelInfo& info = (*version)->info;
  const std::string model = absl::StrCat(info.name(), ":", info.version());
  const tabletop::Categorizer* categorizer = (*version)->runtime->categorizer();
  if (categorizer == nullptr) {
    return absl::FailedPreconditionError(absl::StrCat("Categorize: model '", model, "' is of kind ",
                                                      kinds::KindName(info.kind()),
                                                      "; Categorize needs a BLN model"));
  }
  const std::map<std::string, std::string> overrides(request.options().begin(),
                                                     request.options().end());
  auto segmentation = categorizer->options().SegmentationFor(overrides);
  if (!segmentation.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("options: ", segmentation.status().message()));
  }
  auto images = ToImages(request.images());
  if (!images.ok()) return images.status();
  const auto decode = std::chrono::steady_clock::now();
  auto cloud = ReadCloudSource(request.cloud(), *s.data_roots, "cloud");
  if (!cloud.ok()) return cloud.status();
  auto points = cloud::ReadPoints(*cloud);
  if (!points.ok()) return points.status();
  const double decode_s = Since(decode);
  auto result = categorizer->Categorize(*cloud, *images, *segmentation, call.cancel());
  if (!result.ok()) return result.status();
  *response->mutable_model() = info;
  Fill(*points, *categorizer, *result, response);
  auto& seconds = *response->mutable_timing()->mutable_seconds();
  seconds["decode"] = decode_s;
  for (const auto& [stage, value] : result->seconds) seconds[stage] = value;
  seconds["total"] = Since(start);
  return absl::OkStatus();
}

}  // namespace percept::server::handlers
