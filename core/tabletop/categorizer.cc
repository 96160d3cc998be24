#include "core/tabletop/categorizer.h"

#include <algorithm>
#include <chrono>
#include <unordered_map>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/tabletop/scoring.h"

namespace percept::tabletop {
namespace {

constexpr uint32_t kVersion = 1;
constexpr char kObjectType[] = "object";
constexpr char kQuery[] = "objectT";

double Since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string Bin(int b) { return absl::StrCat("b", b); }

std::string ObjectName(size_t k) { return absl::StrCat("o", k); }

// The learned functions of the declarations and the values feeding each.
std::map<std::string, std::vector<double>> LearnedValues(
    const bln::Declarations& d, const std::vector<std::vector<LabeledObject>>& views) {
  std::map<std::string, std::vector<double>> values;
  for (const auto& f : d.functions) {
    if (!f.relation && f.domain == bln::Function::Domain::kLearned) values[f.name];
  }
  for (const auto& view : views) {
    for (const auto& object : view) {
      for (const auto& [name, value] : object.features.attributes) {
        if (auto it = values.find(name); it != values.end()) it->second.push_back(value);
      }
      for (const auto& e : object.features.ellipses) {
        if (auto it = values.find("ellipse_ratio"); it != values.end())
          it->second.push_back(e.ratio);
        if (auto it = values.find("ellipse_tilt"); it != values.end())
          it->second.push_back(e.tilt_deg);
      }
    }
  }
  return values;
}

absl::Status ParseDouble(const std::map<std::string, std::string>& p, const char* key,
                         double* out) {
  const auto it = p.find(key);
  if (it == p.end()) return absl::OkStatus();
  if (!absl::SimpleAtod(it->second, out))
    return absl::InvalidArgumentError(absl::StrCat(key, ": not a number: '", it->second, "'"));
  return absl::OkStatus();
}

absl::Status ParseInt(const std::map<std::string, std::string>& p, const char* key, int* out) {
  const auto it = p.find(key);
  if (it == p.end()) return absl::OkStatus();
  if (!absl::SimpleAtoi(it->second, out))
    return absl::InvalidArgumentError(absl::StrCat(key, ": not an integer: '", it->second, "'"));
  return absl::OkStatus();
}

// "true" or "false", as the server's bool parameters are spelled.
absl::Status ParseBool(const std::map<std::string, std::string>& p, const char* key, bool* out) {
  const auto it = p.find(key);
  if (it == p.end()) return absl::OkStatus();
  if (it->second != "true" && it->second != "false") {
    return absl::InvalidArgumentError(absl::StrCat(key, ": true or false"));
  }
  *out = it->second == "true";
  return absl::OkStatus();
}

absl::Status ParseUp(const std::string& text, Eigen::Vector3f* up) {
  std::vector<std::string> parts = absl::StrSplit(text, ',');
  if (parts.size() != 3) return absl::InvalidArgumentError("up: expected x,y,z");
  for (int k = 0; k < 3; ++k) {
    if (!absl::SimpleAtof(parts[k], &(*up)[k]))
      return absl::InvalidArgumentError(absl::StrCat("up: not a number: '", parts[k], "'"));
  }
  return absl::OkStatus();
}

// The parameter keys of the segmentation: a request may override them.
const std::vector<std::string>& SegmentationKeys() {
  static const std::vector<std::string> keys = {"up",
                                                "plane_distance",
                                                "near_height",
                                                "cluster_tolerance",
                                                "min_cluster_points",
                                                "min_component_points",
                                                "use_amplitude",
                                                "range_compensated_amplitude",
                                                "flying_pixel_jump",
                                                "low_confidence_share",
                                                "low_confidence_depth",
                                                "amplitude_components",
                                                "low_confidence_ray_height",
                                                "component_smooth_deg"};
  return keys;
}

// Every key of CategorizerOptions::FromParameters.
const std::vector<std::string>& ParameterKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> all = {"laplace", "min_iou", "ambiguous_class", "without"};
    all.insert(all.end(), SegmentationKeys().begin(), SegmentationKeys().end());
    all.insert(all.end(), {"max_clusters", "folds"});
    return all;
  }();
  return keys;
}

}  // namespace

absl::StatusOr<CategorizerOptions> CategorizerOptions::FromParameters(
    const std::map<std::string, std::string>& p) {
  const std::vector<std::string>& kKeys = ParameterKeys();
  for (const auto& [key, value] : p) {
    if (std::find(kKeys.begin(), kKeys.end(), key) == kKeys.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown parameter '", key, "' (known: ", absl::StrJoin(kKeys, ", "), ")"));
    }
  }
  CategorizerOptions o;
  std::vector<absl::Status> statuses = {
      ParseDouble(p, "laplace", &o.laplace),
      ParseDouble(p, "min_iou", &o.min_iou),
      ParseDouble(p, "plane_distance", &o.segmentation.plane_distance),
      ParseDouble(p, "near_height", &o.segmentation.near_height),
      ParseDouble(p, "cluster_tolerance", &o.segmentation.cluster_tolerance),
      ParseDouble(p, "flying_pixel_jump", &o.segmentation.flying_pixel_jump),
      ParseDouble(p, "low_confidence_share", &o.segmentation.low_confidence_share),
      ParseDouble(p, "low_confidence_depth", &o.segmentation.low_confidence_depth),
      ParseDouble(p, "component_smooth_deg", &o.segmentation.component_smooth_deg),
      ParseInt(p, "min_cluster_points", &o.segmentation.min_cluster_points),
      ParseInt(p, "min_component_points", &o.segmentation.min_component_points),
      ParseInt(p, "max_clusters", &o.discretizer.max_clusters),
      ParseInt(p, "folds", &o.discretizer.folds),
      ParseBool(p, "use_amplitude", &o.segmentation.use_amplitude),
      ParseBool(p, "range_compensated_amplitude", &o.segmentation.range_compensated_amplitude),
      ParseBool(p, "low_confidence_ray_height", &o.segmentation.low_confidence_ray_height),
      ParseBool(p, "amplitude_components", &o.segmentation.amplitude_components)};
  for (const auto& s : statuses) {
    if (!s.ok()) return s;
  }
  if (auto it = p.find("ambiguous_class"); it != p.end()) o.ambiguous_class = it->second;
  if (auto it = p.find("without"); it != p.end() && !it->second.empty()) {
    o.without = absl::StrSplit(it->second, ',');
  }
  if (auto it = p.find("up"); it != p.end()) {
    if (auto s = ParseUp(it->second, &o.segmentation.up); !s.ok()) return s;
  }
  if (auto s = o.Validate(); !s.ok()) return s;
  return o;
}

std::map<std::string, std::string> CategorizerOptions::ToParameters() const {
  const auto& u = segmentation.up;
  return {
      {"laplace", absl::StrCat(laplace)},
      {"min_iou", absl::StrCat(min_iou)},
      {"ambiguous_class", ambiguous_class},
      {"without", absl::StrJoin(without, ",")},
      {"up", absl::StrCat(u.x(), ",", u.y(), ",", u.z())},
      {"plane_distance", absl::StrCat(segmentation.plane_distance)},
      {"near_height", absl::StrCat(segmentation.near_height)},
      {"cluster_tolerance", absl::StrCat(segmentation.cluster_tolerance)},
      {"min_cluster_points", absl::StrCat(segmentation.min_cluster_points)},
      {"min_component_points", absl::StrCat(segmentation.min_component_points)},
      {"use_amplitude", segmentation.use_amplitude ? "true" : "false"},
      {"range_compensated_amplitude", segmentation.range_compensated_amplitude ? "true" : "false"},
      {"flying_pixel_jump", absl::StrCat(segmentation.flying_pixel_jump)},
      {"low_confidence_share", absl::StrCat(segmentation.low_confidence_share)},
      {"low_confidence_depth", absl::StrCat(segmentation.low_confidence_depth)},
      {"amplitude_components", segmentation.amplitude_components ? "true" : "false"},
      {"low_confidence_ray_height", segmentation.low_confidence_ray_height ? "true" : "false"},
      {"component_smooth_deg", absl::StrCat(segmentation.component_smooth_deg)},
      {"max_clusters", absl::StrCat(discretizer.max_clusters)},
      {"folds", absl::StrCat(discretizer.folds)}};
}

absl::StatusOr<SegmentationOptions> CategorizerOptions::SegmentationFor(
    const std::map<std::string, std::string>& overrides) const {
  const std::vector<std::string>& kSegmentationKeys = SegmentationKeys();
  std::map<std::string, std::string> merged = ToParameters();
  for (const auto& [key, value] : overrides) {
    if (std::find(kSegmentationKeys.begin(), kSegmentationKeys.end(), key) ==
        kSegmentationKeys.end()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "'", key, "' cannot be set per request (known: ", absl::StrJoin(kSegmentationKeys, ", "),
          "; the others are fixed by training)"));
    }
    merged[key] = value;
  }
  auto options = FromParameters(merged);
  if (!options.ok()) return options.status();
  return options->segmentation;
}

absl::Status CategorizerOptions::Validate() const {
  if (auto s = segmentation.Validate(); !s.ok()) return s;
  if (auto s = features.Validate(); !s.ok()) return s;
  if (auto s = discretizer.Validate(); !s.ok()) return s;
  if (!(laplace >= 0)) return absl::InvalidArgumentError("laplace: must be >= 0");
  if (!(min_iou > 0 && min_iou <= 1))
    return absl::InvalidArgumentError("min_iou: must be in (0, 1]");
  return absl::OkStatus();
}

absl::StatusOr<std::vector<LabeledObject>> ExtractLabeledObjects(const TrainingView& view,
                                                                 int ambiguous,
                                                                 const CategorizerOptions& o,
                                                                 const CancelToken& cancel) {
  const size_t n = view.cloud->size();
  if (view.category.size() != n || view.instance.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(view.source, ": ", view.category.size(),
                                                   " categories and ", view.instance.size(),
                                                   " instance ids for ", n, " points"));
  }
  auto seg = Segment(*view.cloud, o.segmentation, cancel);
  if (!seg.ok()) return seg.status();
  auto features = ComputeFeatures(*view.cloud, *seg, view.images, o.features);
  if (!features.ok()) return features.status();
  std::vector<LabeledObject> out;
  for (size_t k = 0; k < seg->objects.size(); ++k) {
    const auto& indices = seg->objects[k].indices;
    const int32_t id = MatchInstance(indices, view.instance, o.min_iou);
    int category = ambiguous;
    if (id >= 0) {
      std::unordered_map<int32_t, int> votes;
      for (uint32_t i : indices) {
        if (view.instance[i] == id && view.category[i] >= 0) ++votes[view.category[i]];
      }
      category = -1;
      int best = 0;
      for (const auto& [c, count] : votes) {
        if (count > best) best = count, category = c;
      }
    }
    if (category >= 0) out.push_back({(*features)[k], category});
  }
  return out;
}

absl::StatusOr<Categorizer> Categorizer::Train(const std::vector<TrainingView>& views,
                                               std::vector<std::string> classes,
                                               const std::string& declarations,
                                               const CategorizerOptions& options,
                                               const JobContext& job) {
  if (auto s = options.Validate(); !s.ok()) return s;
  int ambiguous = -1;
  if (!options.ambiguous_class.empty()) {
    const auto it = std::find(classes.begin(), classes.end(), options.ambiguous_class);
    ambiguous = static_cast<int>(it - classes.begin());
    if (it == classes.end()) classes.push_back(options.ambiguous_class);
  }
  std::vector<std::vector<LabeledObject>> objects;
  for (size_t v = 0; v < views.size(); ++v) {
    if (job.cancel.Cancelled()) return absl::CancelledError("training cancelled");
    auto extracted = ExtractLabeledObjects(views[v], ambiguous, options, job.cancel);
    if (!extracted.ok()) return extracted.status();
    objects.push_back(*std::move(extracted));
    job.Report("features", 0.9 * (v + 1) / views.size(),
               absl::StrCat(views[v].source, ": ", objects.back().size(), " objects"));
  }
  job.Report("optimizing", 0.9, "EM discretization and CPT counts");
  return TrainOnObjects(objects, std::move(classes), declarations, options, job.cancel);
}

absl::StatusOr<Categorizer> Categorizer::TrainOnObjects(
    const std::vector<std::vector<LabeledObject>>& views, std::vector<std::string> classes,
    const std::string& declarations, const CategorizerOptions& options, const CancelToken& cancel) {
  if (auto s = options.Validate(); !s.ok()) return s;
  if (!options.ambiguous_class.empty() &&
      std::find(classes.begin(), classes.end(), options.ambiguous_class) == classes.end()) {
    classes.push_back(options.ambiguous_class);
  }
  auto parsed = bln::Declarations::Parse(declarations);
  if (!parsed.ok()) return parsed.status();
  const bln::Declarations d = parsed->Without(options.without);
  if (d.functions[d.query].name != kQuery)
    return absl::InvalidArgumentError(absl::StrCat("declarations: the query must be ", kQuery));
  Categorizer c;
  c.classes_ = std::move(classes);
  c.options_ = options;
  c.declarations_ = declarations;
  std::map<std::string, std::vector<std::string>> learned;
  for (const auto& [name, values] : LearnedValues(d, views)) {
    if (cancel.Cancelled()) return absl::CancelledError("training cancelled");
    if (values.empty()) {
      learned[name] = {Bin(0)};
      continue;
    }
    auto disc = bln::Discretizer::Fit(values, options.discretizer);
    if (!disc.ok())
      return absl::InvalidArgumentError(absl::StrCat(name, ": ", disc.status().message()));
    for (int b = 0; b < disc->bins(); ++b) learned[name].push_back(Bin(b));
    c.discretizers_.emplace(name, *std::move(disc));
  }
  auto network = bln::Network::Create(d, c.classes_, learned);
  if (!network.ok()) return network.status();
  std::vector<bln::World> worlds;
  for (const auto& view : views) {
    std::vector<ObjectFeatures> features;
    for (const auto& o : view) features.push_back(o.features);
    worlds.push_back(c.MakeWorld(features));
    for (size_t k = 0; k < view.size(); ++k) {
      worlds.back().evidence[bln::GroundKey(kQuery, {ObjectName(k)})] =
          c.classes_[view[k].category];
    }
    c.training_objects_ += static_cast<uint32_t>(view.size());
  }
  c.training_scenes_ = static_cast<uint32_t>(views.size());
  if (auto s = network->Learn(worlds, options.laplace, cancel); !s.ok()) return s;
  c.network_ = std::make_shared<const bln::Network>(*std::move(network));
  return c;
}

bln::World Categorizer::MakeWorld(const std::vector<ObjectFeatures>& objects) const {
  bln::World w;
  auto& entities = w.entities;
  entities[kObjectType];
  entities["component"];
  entities["ellipse"];
  auto bin = [&](const std::string& function, double value) -> std::optional<std::string> {
    const auto it = discretizers_.find(function);
    if (it == discretizers_.end()) return std::nullopt;
    return Bin(it->second.Bin(value));
  };
  for (size_t k = 0; k < objects.size(); ++k) {
    const std::string o = ObjectName(k);
    const ObjectFeatures& f = objects[k];
    entities[kObjectType].push_back(o);
    for (const auto& [name, value] : f.attributes) {
      if (auto b = bin(name, value)) w.evidence[bln::GroundKey(name, {o})] = *b;
    }
    // Discrete attributes (appearance): evidence as they are, where the
    // model has their function (one without it ignores them).
    for (const auto& [name, value] : f.labels) {
      if (!network_ || network_->declarations().FindFunction(name) >= 0)
        w.evidence[bln::GroundKey(name, {o})] = value;
    }
    std::vector<std::string> comps;
    for (size_t j = 0; j < f.components.size(); ++j) {
      comps.push_back(absl::StrCat(o, "c", j));
      entities["component"].push_back(comps.back());
      w.facts["hasComponent"].insert({o, comps.back()});
      w.evidence[bln::GroundKey("componentT", {comps.back()})] = RoleName(f.components[j].role);
    }
    for (const auto& r : f.relations) {
      const std::vector<std::string> pair = {comps[r.first], comps[r.second]};
      w.facts["mainPart"].insert(pair);
      w.evidence[bln::GroundKey("level", pair)] = r.level;
      w.evidence[bln::GroundKey("depth", pair)] = r.depth;
    }
    for (size_t j = 0; j < f.ellipses.size(); ++j) {
      const std::string e = absl::StrCat(o, "e", j);
      entities["ellipse"].push_back(e);
      w.facts["isEllipseOf"].insert({e, o});
      if (auto b = bin("ellipse_ratio", f.ellipses[j].ratio))
        w.evidence[bln::GroundKey("ellipse_ratio", {e})] = *b;
      if (auto b = bin("ellipse_tilt", f.ellipses[j].tilt_deg))
        w.evidence[bln::GroundKey("ellipse_tilt", {e})] = *b;
    }
  }
  // Drop what the declarations do not know (e.g. relations of an ablation).
  const auto& d = network_ ? network_->declarations() : bln::Declarations{};
  for (auto it = w.facts.begin(); it != w.facts.end();) {
    it = network_ && d.FindFunction(it->first) < 0 ? w.facts.erase(it) : std::next(it);
  }
  return w;
}

absl::StatusOr<std::vector<CategorizedObject>> Categorizer::Infer(
    const std::vector<ObjectFeatures>& features, const CancelToken& cancel) const {
  bln::World world = MakeWorld(features);
  auto net = network_->Ground(world);
  if (!net.ok()) return net.status();
  std::vector<CategorizedObject> out;
  for (size_t k = 0; k < features.size(); ++k) {
    if (cancel.Cancelled()) return absl::CancelledError("inference cancelled");
    CategorizedObject obj;
    obj.features = features[k];
    const std::string prefix = ObjectName(k);
    for (const auto& [key, value] : world.evidence) {
      const size_t open = key.find('(');
      if (key.compare(open + 1, prefix.size(), prefix) == 0 &&
          (key[open + 1 + prefix.size()] == ')' || key[open + 1 + prefix.size()] == 'c' ||
           key[open + 1 + prefix.size()] == 'e')) {
        obj.evidence[key] = value;
      }
    }
    auto posterior = network_->Posterior(*net, net->Find(bln::GroundKey(kQuery, {prefix})));
    if (!posterior.ok()) return posterior.status();
    obj.posterior = *std::move(posterior);
    obj.category = static_cast<int>(std::max_element(obj.posterior.begin(), obj.posterior.end()) -
                                    obj.posterior.begin());
    obj.confidence = obj.posterior[obj.category];
    out.push_back(std::move(obj));
  }
  return out;
}

absl::StatusOr<SceneResult> Categorizer::Categorize(const cloud::PointCloud& cloud,
                                                    const SceneImages& images,
                                                    const CancelToken& cancel) const {
  return Categorize(cloud, images, options_.segmentation, cancel);
}

absl::StatusOr<SceneResult> Categorizer::Categorize(const cloud::PointCloud& cloud,
                                                    const SceneImages& images,
                                                    const SegmentationOptions& segmentation,
                                                    const CancelToken& cancel) const {
  if (auto s = segmentation.Validate(); !s.ok()) return s;
  SceneResult result;
  auto start = std::chrono::steady_clock::now();
  auto seg = Segment(cloud, segmentation, cancel);
  if (!seg.ok()) return seg.status();
  result.segmentation = *std::move(seg);
  result.seconds["segmentation"] = Since(start);
  start = std::chrono::steady_clock::now();
  auto features = ComputeFeatures(cloud, result.segmentation, images, options_.features);
  if (!features.ok()) return features.status();
  result.seconds["features"] = Since(start);
  start = std::chrono::steady_clock::now();
  auto objects = Infer(*features, cancel);
  if (!objects.ok()) return objects.status();
  result.seconds["inference"] = Since(start);
  result.objects = *std::move(objects);
  for (size_t k = 0; k < result.objects.size(); ++k) {
    result.objects[k].candidate = &result.segmentation.objects[k];
  }
  return result;
}

void Categorizer::ToProto(v1::BlnParams* p) const {
  p->set_version(kVersion);
  p->set_declarations(declarations_);
  for (const auto& c : classes_) p->add_classes(c);
  for (const auto& [name, d] : discretizers_) {
    auto* e = p->add_discretizers();
    e->set_feature(name);
    e->mutable_mean()->Assign(d.means().begin(), d.means().end());
    e->mutable_sigma()->Assign(d.sigmas().begin(), d.sigmas().end());
    e->mutable_weight()->Assign(d.weights().begin(), d.weights().end());
  }
  for (size_t k = 0; k < network_->declarations().fragments.size(); ++k) {
    const auto& cpt = network_->Cpt(static_cast<int>(k));
    p->add_cpts()->mutable_values()->Assign(cpt.begin(), cpt.end());
  }
  for (const auto& [key, value] : options_.ToParameters()) (*p->mutable_options())[key] = value;
  p->set_training_objects(training_objects_);
  p->set_training_scenes(training_scenes_);
}

absl::StatusOr<Categorizer> Categorizer::FromProto(const v1::BlnParams& p) {
  if (p.version() != kVersion)
    return absl::InvalidArgumentError(
        absl::StrCat("bln.version: ", p.version(), " is not ", kVersion));
  std::map<std::string, std::string> stored(p.options().begin(), p.options().end());
  // Models saved before these options existed: components by role only,
  // max_height of low-confidence regions from their points.
  stored.emplace("amplitude_components", "false");
  stored.emplace("low_confidence_ray_height", "false");
  stored.emplace("component_smooth_deg", "0");
  auto options = CategorizerOptions::FromParameters(stored);
  if (!options.ok())
    return absl::InvalidArgumentError(absl::StrCat("bln.options: ", options.status().message()));
  auto parsed = bln::Declarations::Parse(p.declarations());
  if (!parsed.ok())
    return absl::InvalidArgumentError(
        absl::StrCat("bln.declarations: ", parsed.status().message()));
  Categorizer c;
  c.classes_.assign(p.classes().begin(), p.classes().end());
  c.options_ = *options;
  c.declarations_ = p.declarations();
  c.training_objects_ = p.training_objects();
  c.training_scenes_ = p.training_scenes();
  std::map<std::string, std::vector<std::string>> learned;
  for (const auto& e : p.discretizers()) {
    auto d = bln::Discretizer::FromParams({e.mean().begin(), e.mean().end()},
                                          {e.sigma().begin(), e.sigma().end()},
                                          {e.weight().begin(), e.weight().end()});
    if (!d.ok())
      return absl::InvalidArgumentError(
          absl::StrCat("bln.discretizers[", e.feature(), "]: ", d.status().message()));
    for (int b = 0; b < d->bins(); ++b) learned[e.feature()].push_back(Bin(b));
    c.discretizers_.emplace(e.feature(), *std::move(d));
  }
  const bln::Declarations d = parsed->Without(options->without);
  for (const auto& f : d.functions) {
    if (!f.relation && f.domain == bln::Function::Domain::kLearned && learned[f.name].empty())
      learned[f.name] = {Bin(0)};
  }
  auto network = bln::Network::Create(d, c.classes_, learned);
  if (!network.ok())
    return absl::InvalidArgumentError(absl::StrCat("bln: ", network.status().message()));
  if (static_cast<size_t>(p.cpts_size()) != d.fragments.size())
    return absl::InvalidArgumentError(absl::StrCat("bln.cpts: ", p.cpts_size(), " tables for ",
                                                   d.fragments.size(), " fragments"));
  for (int k = 0; k < p.cpts_size(); ++k) {
    const auto& v = p.cpts(k).values();
    if (auto s = network->SetCpt(k, {v.begin(), v.end()}); !s.ok())
      return absl::InvalidArgumentError(absl::StrCat("bln.cpts: ", s.message()));
  }
  c.network_ = std::make_shared<const bln::Network>(*std::move(network));
  return c;
}

}  // namespace percept::tabletop
