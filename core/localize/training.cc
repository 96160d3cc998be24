#include "core/localize/training.h"

#include <array>

#include <opencv2/core.hpp>

#include "absl/strings/str_cat.h"

namespace percept::localize {

LocalizerTrainOptions::LocalizerTrainOptions() {
  cascade.max_stages = 18;
  cascade.features_per_stage = 3000;
}

absl::Status LocalizerTrainOptions::Validate() const {
  if (absl::Status s = cascade.Validate(); !s.ok()) return s;
  if (absl::Status s = render.Validate(); !s.ok()) return s;
  if (absl::Status s = gas.Validate(); !s.ok()) return s;
  if (!(model_voxel > 0)) return absl::InvalidArgumentError("model_voxel must be > 0");
  return absl::OkStatus();
}

namespace {

// Per class and modality (0 depth, 1 reflectance).
struct ClassData {
  std::array<std::vector<cv::Mat>, 2> positives;
  std::array<std::vector<NegativeImage>, 2> negatives;
  cloud::Points model;
  bool surface = false;  // `model` is a surface model (TrainingScan::surfaces).
};

absl::Status CheckScan(const TrainingScan& scan) {
  const size_t n = scan.cloud.size();
  if (n == 0) return absl::InvalidArgumentError(scan.source + ": the scan has no points");
  if (scan.labels.size() != n || scan.instances.size() != n)
    return absl::InvalidArgumentError(absl::StrCat(scan.source, ": ", scan.labels.size(),
                                                   " labels and ", scan.instances.size(),
                                                   " instances for ", n, " points"));
  return absl::OkStatus();
}

absl::Status AddScan(const TrainingScan& scan, const std::vector<ObjectClass>& classes,
                     const LocalizerTrainOptions& o, std::vector<ClassData>* data) {
  if (absl::Status s = CheckScan(scan); !s.ok()) return s;
  auto views = Render(scan.cloud, o.render, true);
  if (!views.ok())
    return absl::InvalidArgumentError(absl::StrCat(scan.source, ": ", views.status().message()));
  auto points = cloud::ReadPoints(scan.cloud);
  if (!points.ok()) return points.status();
  for (const RenderedView& view : *views) {
    const std::vector<TruthBox> truth =
        TruthBoxes(view, scan.labels, scan.instances, classes, scan.objects);
    for (size_t c = 0; c < classes.size(); ++c) {
      ClassData& d = (*data)[c];
      std::vector<cv::Rect> exclude;
      for (const TruthBox& t : truth) {
        if (t.class_index != static_cast<int>(c)) continue;
        exclude.emplace_back(t.box.x - t.box.width / 4, t.box.y - t.box.height / 4,
                             t.box.width * 3 / 2, t.box.height * 3 / 2);
        if (!t.valid) continue;
        for (int m = 0; m < 2; ++m) {
          const cv::Mat patch = Patch(m == 0 ? view.depth8 : view.reflectance8, t.box,
                                      classes[c].width, classes[c].height);
          d.positives[m].push_back(patch);
          if (o.mirror) {
            cv::Mat mirrored;
            cv::flip(patch, mirrored, 1);
            d.positives[m].push_back(mirrored);
          }
        }
      }
      d.negatives[0].push_back({view.depth8, exclude});
      d.negatives[1].push_back({view.reflectance8, exclude});
    }
  }
  // Point models: a surface model where the scan gives one, else the
  // points of posed objects, in their frames (mixed pixels carry the
  // instance too: only the points in the object's box).
  for (const ObjectBox& object : scan.objects) {
    auto surface = scan.surfaces.find(object.instance);
    if (surface == scan.surfaces.end()) continue;
    for (size_t i = 0; i < points->size(); ++i) {
      if (scan.instances[i] != object.instance) continue;
      for (size_t c = 0; c < classes.size(); ++c)
        if (classes[c].label == scan.labels[i] && !(*data)[c].surface)
          (*data)[c].model = surface->second, (*data)[c].surface = true;
      break;
    }
  }
  for (const ObjectBox& object : scan.objects) {
    const Eigen::Isometry3d object_from_world = object.pose.inverse();
    for (size_t i = 0; i < points->size(); ++i) {
      if (scan.instances[i] != object.instance || !(*points)[i].allFinite()) continue;
      const Eigen::Vector3d local = object_from_world * (*points)[i].cast<double>();
      if (((local - object.center).cwiseAbs() - object.size / 2).maxCoeff() > 0.02) continue;
      for (size_t c = 0; c < classes.size(); ++c)
        if (classes[c].label == scan.labels[i] && !(*data)[c].surface)
          (*data)[c].model.push_back(local.cast<float>());
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::vector<ClassModel>> TrainLocalizer(const std::vector<TrainingScan>& scans,
                                                       const std::vector<ObjectClass>& classes,
                                                       const LocalizerTrainOptions& o,
                                                       const JobContext& job,
                                                       std::vector<ClassTrainReport>* report) {
  if (absl::Status s = o.Validate(); !s.ok()) return s;
  if (classes.empty()) return absl::InvalidArgumentError("localizer training: no classes");
  if (scans.empty()) return absl::InvalidArgumentError("localizer training: no scans");
  // Rendering takes the first 10 % of the progress, the cascades the rest.
  std::vector<ClassData> data(classes.size());
  for (size_t s = 0; s < scans.size(); ++s) {
    if (job.cancel.Cancelled()) return absl::CancelledError("localizer training cancelled");
    if (absl::Status st = AddScan(scans[s], classes, o, &data); !st.ok()) return st;
    job.Report("features", 0.1 * (s + 1) / scans.size(),
               absl::StrCat("rendered ", scans[s].source));
  }
  std::vector<ClassModel> models;
  if (report) report->clear();
  const double cascades = 2.0 * classes.size();
  for (size_t c = 0; c < classes.size(); ++c) {
    if (data[c].positives[0].empty())
      return absl::InvalidArgumentError(absl::StrCat(
          "class '", classes[c].name, "': no instance is seen whole in any training view"));
    ClassModel model;
    model.object = classes[c];
    ClassTrainReport class_report;
    class_report.name = classes[c].name;
    class_report.positives = static_cast<int>(data[c].positives[0].size());
    for (int m = 0; m < 2; ++m) {
      TrainOptions to = o.cascade;
      to.width = classes[c].width;
      to.height = classes[c].height;
      to.seed = o.cascade.seed + 2 * c + m;
      const std::string name = classes[c].name + (m == 0 ? "/depth" : "/reflectance");
      const double base = 0.1 + 0.9 * (2 * c + m) / cascades;
      JobContext inner{job.cancel, [&](std::string_view, double f, std::string_view message) {
                         job.Report("optimizing", base + 0.9 * f / cascades,
                                    absl::StrCat(name, ": ", std::string(message)));
                       }};
      TrainReport& r = m == 0 ? class_report.depth : class_report.reflectance;
      auto cascade = TrainCascade(data[c].positives[m], data[c].negatives[m], to, inner, &r);
      if (!cascade.ok()) {
        if (cascade.status().code() == absl::StatusCode::kCancelled) return cascade.status();
        return absl::Status(cascade.status().code(),
                            absl::StrCat(name, ": ", cascade.status().message()));
      }
      cascade->name = name;
      (m == 0 ? model.depth : model.reflectance) = *std::move(cascade);
    }
    model.points = std::move(data[c].model);
    if (model.points.size() < static_cast<size_t>(o.gas.samples)) model.points.clear();
    if (absl::Status s = Prepare(&model, o.gas, o.model_voxel); !s.ok()) return s;
    class_report.model_points = static_cast<int>(model.points.size());
    if (report) report->push_back(std::move(class_report));
    models.push_back(std::move(model));
  }
  return models;
}

}  // namespace percept::localize
