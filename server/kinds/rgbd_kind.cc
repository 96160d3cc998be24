// Model kinds RGBD_MRF and GEOMETRIC (core/rgbd, rgbd-mrf paper): both label
// an organized RGB-D cloud (x y z + rgb/rgba, one point per pixel) with the
// classes wall, ground, object and return the segments they found
// (superpixels for the MRF, walls / ground / object groups for the
// baseline). RGBD_MRF trains from labeled organized clouds whose classes
// include wall, ground and object (others are ignored); GEOMETRIC needs no
// data: Train stores its options.
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/rgbd/model_proto.h"
#include "core/rgbd/params.h"
#include "server/kinds/kind.h"

namespace percept::server::kinds {
namespace {

const std::vector<std::string>& RgbdClasses() {
  static const std::vector<std::string> names(rgbd::kClassNames.begin(), rgbd::kClassNames.end());
  return names;
}

absl::Status CheckClasses(const v1::Model& model, const char* kind) {
  const auto& names = model.info().class_names();
  if (std::vector<std::string>(names.begin(), names.end()) != RgbdClasses()) {
    return absl::InvalidArgumentError(
        absl::StrCat("info.class_names: a ", kind, " model has the classes wall, ground, object"));
  }
  return absl::OkStatus();
}

class MrfRuntime final : public Runtime {
 public:
  explicit MrfRuntime(rgbd::MrfModel model) : model_(std::move(model)) {}
  bool CanLabel() const override { return true; }
  absl::StatusOr<Labeling> Label(const cloud::PointCloud& cloud,
                                 const CancelToken& cancel) const override {
    auto frame = rgbd::FrameFromCloud(cloud);
    if (!frame.ok()) return frame.status();
    auto r = rgbd::LabelMrf(model_, *frame, cancel);
    if (!r.ok()) return r.status();
    return Labeling{std::move(r->labels), std::move(r->confidence), std::move(r->segments),
                    nullptr};
  }

 private:
  const rgbd::MrfModel model_;
};

class GeometricRuntime final : public Runtime {
 public:
  explicit GeometricRuntime(rgbd::GeometricOptions options) : options_(std::move(options)) {}
  bool CanLabel() const override { return true; }
  absl::StatusOr<Labeling> Label(const cloud::PointCloud& cloud,
                                 const CancelToken& cancel) const override {
    auto frame = rgbd::FrameFromCloud(cloud);
    if (!frame.ok()) return frame.status();
    auto r = rgbd::SegmentGeometric(*frame, options_, cancel);
    if (!r.ok()) return r.status();
    // No probabilistic output: 1 where a class was assigned, 0 elsewhere.
    std::vector<float> confidence(r->labels.size());
    for (size_t i = 0; i < confidence.size(); ++i) confidence[i] = r->labels[i] >= 0 ? 1.f : 0.f;
    return Labeling{std::move(r->labels), std::move(confidence), std::move(r->segments), nullptr};
  }

 private:
  const rgbd::GeometricOptions options_;
};

class RgbdMrf final : public Kind {
 public:
  v1::ModelKind kind() const override { return v1::RGBD_MRF; }

  absl::Status ValidateParameters(const Parameters& parameters) const override {
    rgbd::MrfOptions options;
    return rgbd::SetMrfOptions(parameters, &options);
  }

  absl::StatusOr<v1::Model> Train(const std::vector<cloud::LabeledCloud>& data,
                                  const std::vector<std::string>& class_names,
                                  const Parameters& parameters,
                                  const JobContext& job) const override {
    rgbd::MrfOptions options;
    if (auto st = rgbd::SetMrfOptions(parameters, &options); !st.ok()) return st;
    // The data's classes onto wall / ground / object by name.
    std::vector<int32_t> to_rgbd(class_names.size(), -1);
    std::vector<bool> seen(rgbd::kNumClasses, false);
    for (size_t k = 0; k < class_names.size(); ++k) {
      for (int c = 0; c < rgbd::kNumClasses; ++c) {
        if (class_names[k] == rgbd::kClassNames[c]) to_rgbd[k] = c, seen[c] = true;
      }
    }
    if (std::find(seen.begin(), seen.end(), false) != seen.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("classes: an RGBD_MRF model needs the classes wall, ground and object; got ",
                       absl::StrJoin(class_names, ", ")));
    }
    std::vector<rgbd::LabeledFrame> frames;
    for (const auto& d : data) {
      auto frame = rgbd::FrameFromCloud(d.cloud);
      if (!frame.ok()) {
        return absl::InvalidArgumentError(absl::StrCat(d.source, ": ", frame.status().message()));
      }
      rgbd::LabeledFrame f{*std::move(frame), {}, d.source};
      f.truth.reserve(d.labels.size());
      for (int32_t l : d.labels) {
        f.truth.push_back(l >= 0 && static_cast<size_t>(l) < to_rgbd.size() ? to_rgbd[l] : -1);
      }
      frames.push_back(std::move(f));
    }
    auto trained = rgbd::TrainMrf(frames, options, job);
    if (!trained.ok()) return trained.status();
    v1::Model model = NewModel(v1::RGBD_MRF, rgbd::MrfOptionsMap(trained->options), RgbdClasses());
    auto& stats = *model.mutable_info()->mutable_training_stats();
    stats["frames"] = static_cast<double>(frames.size());
    stats["regions"] = trained->regions_trained;
    rgbd::MrfToProto(*trained, model.mutable_rgbd_mrf());
    return model;
  }

  absl::StatusOr<std::shared_ptr<const Runtime>> Load(const v1::Model& model) const override {
    if (model.params_case() != v1::Model::kRgbdMrf) {
      return absl::InvalidArgumentError("rgbd_mrf: an RGBD_MRF model needs rgbd_mrf parameters");
    }
    if (auto st = CheckClasses(model, "RGBD_MRF"); !st.ok()) return st;
    auto parsed = rgbd::MrfFromProto(model.rgbd_mrf());
    if (!parsed.ok()) return absl::InvalidArgumentError(parsed.status().message());
    return std::make_shared<const MrfRuntime>(*std::move(parsed));
  }
};

class Geometric final : public Kind {
 public:
  v1::ModelKind kind() const override { return v1::GEOMETRIC; }

  absl::Status ValidateParameters(const Parameters& parameters) const override {
    rgbd::GeometricOptions options;
    return rgbd::SetGeometricOptions(parameters, &options);
  }

  absl::StatusOr<v1::Model> Train(const std::vector<cloud::LabeledCloud>&,
                                  const std::vector<std::string>&, const Parameters& parameters,
                                  const JobContext& job) const override {
    rgbd::GeometricOptions options;
    if (auto st = rgbd::SetGeometricOptions(parameters, &options); !st.ok()) return st;
    v1::Model model = NewModel(v1::GEOMETRIC, rgbd::GeometricOptionsMap(options), RgbdClasses());
    rgbd::GeometricToProto(options, model.mutable_geometric());
    job.Report("done", 1.0, "the geometric baseline has no parameters to learn");
    return model;
  }

  absl::StatusOr<std::shared_ptr<const Runtime>> Load(const v1::Model& model) const override {
    if (model.params_case() != v1::Model::kGeometric) {
      return absl::InvalidArgumentError("geometric: a GEOMETRIC model needs geometric parameters");
    }
    if (auto st = CheckClasses(model, "GEOMETRIC"); !st.ok()) return st;
    auto options = rgbd::GeometricFromProto(model.geometric());
    if (!options.ok()) return absl::InvalidArgumentError(options.status().message());
    return std::make_shared<const GeometricRuntime>(*std::move(options));
  }
};

}  // namespace

const Kind& RgbdMrfKind() {
  static const RgbdMrf kind;
  return kind;
}

const Kind& GeometricKind() {
  static const Geometric kind;
  return kind;
}

}  // namespace percept::server::kinds
