#include "core/kitchen/semantic_map.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <variant>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/kitchen/world_frame.h"

namespace percept::kitchen {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int IndexOf(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

using Field = std::variant<double*, int*, uint64_t*>;
std::vector<std::pair<std::string, Field>> Fields(MapOptions* o) {
  return {{"planes.coarse_cell", &o->planes.coarse_cell},
          {"planes.refine_levels", &o->planes.refine_levels},
          {"planes.coarse_distance", &o->planes.coarse_distance},
          {"planes.point_distance", &o->planes.point_distance},
          {"planes.max_iterations", &o->planes.max_iterations},
          {"planes.max_planes", &o->planes.max_planes},
          {"planes.min_plane_points", &o->planes.min_plane_points},
          {"planes.seed", &o->planes.seed},
          {"regions.min_leaf", &o->regions.min_leaf},
          {"regions.stopper_radius", &o->regions.stopper_radius},
          {"regions.stopper_min", &o->regions.stopper_min},
          {"regions.stopper_depth", &o->regions.stopper_depth},
          {"regions.min_region_points", &o->regions.min_region_points},
          {"regions.split_coverage", &o->regions.split_coverage},
          {"regions.min_split_piece", &o->regions.min_split_piece},
          {"fixtures.cluster_tolerance", &o->fixtures.cluster_tolerance},
          {"fixtures.min_points", &o->fixtures.min_points},
          {"fixtures.line_distance", &o->fixtures.line_distance},
          {"fixtures.circle_distance", &o->fixtures.circle_distance},
          {"fixtures.min_inlier_share", &o->fixtures.min_inlier_share},
          {"fixtures.pretest_points", &o->fixtures.pretest_points},
          {"fixtures.edge_inset", &o->fixtures.edge_inset},
          {"fixtures.max_handle_span", &o->fixtures.max_handle_span},
          {"fixtures.margin", &o->fixtures.margin},
          {"crf.l2", &o->crf.l2},
          {"crf.max_iterations", &o->crf.max_iterations},
          {"neighbour_gap", &o->neighbour_gap},
          {"hinge_depth", &o->hinge_depth},
          {"hinge_along_handle", &o->hinge_along_handle},
          {"no_fixture_distance", &o->no_fixture_distance},
          {"sparse_spacing", &o->sparse_spacing},
          {"max_sparse_scale", &o->max_sparse_scale},
          {"oblique_min_deg", &o->oblique_min_deg},
          {"oblique_max_deg", &o->oblique_max_deg}};
}

// The items of one CRF and their graph.
struct Stage {
  std::vector<int> items;  // Region indices.
  CrfGraph graph;
};

// Neighbours: regions of the same plane whose boxes are within `gap` (the
// pieces of one wall, the fronts of one row). Edges across planes made the
// associative potentials pull walls towards the furniture next to them.
Stage MakeStage(const std::vector<int>& items, const std::vector<Region>& regions,
                const std::vector<RegionGeometry>& geometry, double gap) {
  Stage s;
  s.items = items;
  std::vector<const RegionGeometry*> g;
  for (int i : items) g.push_back(&geometry[i]);
  for (const auto& [a, b] : NeighbourPairs(g, gap)) {
    if (regions[items[a]].plane == regions[items[b]].plane) s.graph.edges.emplace_back(a, b);
  }
  return s;
}

// Angle in [0, 45] degrees between the vertical normals a and b, modulo 90.
double FoldedAngleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const double c = std::min(1.0, std::abs(static_cast<double>(a.dot(b))));
  const double deg = std::acos(c) * 180 / std::numbers::pi;
  return std::min(deg, 90 - deg);
}

// Height of the largest region with `label` (by `label_of`), if any.
template <typename LabelOf>
std::optional<double> LevelOf(const std::vector<Region>& regions,
                              const std::vector<RegionGeometry>& geometry, const std::string& label,
                              LabelOf label_of) {
  int best = -1;
  for (size_t r = 0; r < regions.size(); ++r) {
    if (regions[r].orientation != Orientation::kHorizontal || label_of(r) != label) continue;
    if (best < 0 || regions[r].points.size() > regions[best].points.size())
      best = static_cast<int>(r);
  }
  if (best < 0) return std::nullopt;
  return geometry[best].centroid.z();
}

struct FaceFixtures {
  RegionGeometry rectangle;  // FaceRectangle.
  std::vector<DetectedFixture> fixtures;
  std::vector<double> features;
};

FaceFixtures FixturesOf(const cloud::Points& points, const Segmentation& seg, int r,
                        const Eigen::Vector3f& dominant, const MapOptions& o) {
  FaceFixtures f;
  RectangleOptions ro;
  ro.stopper_min = o.regions.stopper_min;
  ro.stopper_depth = std::max(o.regions.stopper_depth, o.regions.stopper_min + 0.03);
  f.rectangle = FaceRectangle(points, seg.off_plane, seg.regions[r], seg.geometry[r], ro);
  const RegionGeometry& g = f.rectangle;
  f.fixtures = FindFixtures(points, seg.off_plane, seg.regions[r], g, r, o.fixtures);
  const FixtureSummary summary =
      SummarizeFixtures(g, seg.regions[r].normal, f.fixtures, o.no_fixture_distance);
  const double facing = std::abs(static_cast<double>(seg.regions[r].normal.dot(dominant)));
  f.features = FurnitureFeatures(g, summary, facing);
  return f;
}

}  // namespace

const std::vector<std::string>& MapClasses() {
  static const std::vector<std::string> kClasses = {"floor",    "table",  "ceiling",   "wall",
                                                    "cupboard", "drawer", "appliance", "side",
                                                    "handle",   "knob"};
  return kClasses;
}
int MapClassIndex(const std::string& name) { return IndexOf(MapClasses(), name); }
const std::vector<std::string>& HorizontalLabels() {
  static const std::vector<std::string> k = {"floor", "table", "ceiling"};
  return k;
}
const std::vector<std::string>& VerticalLabels() {
  static const std::vector<std::string> k = {"wall", "furniture"};
  return k;
}
const std::vector<std::string>& FurnitureLabels() {
  static const std::vector<std::string> k = {"cupboard", "drawer", "appliance", "side"};
  return k;
}

absl::Status MapOptions::Validate() const {
  if (auto s = planes.Validate(); !s.ok()) return s;
  if (auto s = regions.Validate(); !s.ok()) return s;
  if (auto s = fixtures.Validate(); !s.ok()) return s;
  if (auto s = crf.Validate(); !s.ok()) return s;
  if (!(neighbour_gap >= 0)) return absl::InvalidArgumentError("neighbour_gap: must be >= 0");
  if (!(hinge_depth >= 0 && hinge_depth < 0.2))
    return absl::InvalidArgumentError("hinge_depth: must be in [0, 0.2)");
  if (hinge_along_handle != 0 && hinge_along_handle != 1)
    return absl::InvalidArgumentError("hinge_along_handle: must be 0 or 1");
  if (!(no_fixture_distance > 0))
    return absl::InvalidArgumentError("no_fixture_distance: must be > 0");
  if (!(sparse_spacing >= 0)) return absl::InvalidArgumentError("sparse_spacing: must be >= 0");
  if (!(max_sparse_scale >= 1 && max_sparse_scale <= 10))
    return absl::InvalidArgumentError("max_sparse_scale: must be in [1, 10]");
  if (!(oblique_min_deg >= 0 && oblique_max_deg <= 45))
    return absl::InvalidArgumentError("oblique_min_deg, oblique_max_deg: must be in [0, 45]");
  return absl::OkStatus();
}

std::map<std::string, std::string> MapOptions::ToParameters() const {
  MapOptions copy = *this;
  std::map<std::string, std::string> out;
  for (const auto& [key, field] : Fields(&copy)) {
    std::string& slot = out[key];
    std::visit([&slot](auto* p) { slot = absl::StrCat(*p); }, field);
  }
  return out;
}

absl::StatusOr<MapOptions> MapOptions::FromParameters(const std::map<std::string, std::string>& p) {
  MapOptions o;
  auto fields = Fields(&o);
  for (const auto& entry : p) {
    const std::string& key = entry.first;
    const std::string& value = entry.second;
    const auto it =
        std::find_if(fields.begin(), fields.end(), [&](const auto& f) { return f.first == key; });
    if (it == fields.end()) {
      std::string known;
      for (const auto& f : fields) absl::StrAppend(&known, known.empty() ? "" : ", ", f.first);
      return absl::InvalidArgumentError(
          absl::StrCat("unknown kitchen parameter '", key, "' (known: ", known, ")"));
    }
    bool ok = std::visit(
        [&](auto* q) {
          using T = std::remove_pointer_t<decltype(q)>;
          if constexpr (std::is_same_v<T, double>) {
            return absl::SimpleAtod(value, q);
          } else if constexpr (std::is_same_v<T, int>) {
            return absl::SimpleAtoi(value, q);
          } else {
            return absl::SimpleAtoi(value, q);
          }
        },
        it->second);
    if (!ok) return absl::InvalidArgumentError(absl::StrCat(key, ": not a number: '", value, "'"));
  }
  if (auto s = o.Validate(); !s.ok()) return s;
  return o;
}

void KitchenModel::ToProto(v1::KitchenCrfParams* proto) const {
  proto->set_version(1);
  horizontal_.ToProto(proto->mutable_horizontal());
  vertical_.ToProto(proto->mutable_vertical());
  furniture_.ToProto(proto->mutable_furniture());
  for (const auto& [k, v] : options_.ToParameters()) (*proto->mutable_options())[k] = v;
  proto->set_training_scans(training_scans);
  proto->set_training_regions(training_regions);
}

absl::StatusOr<KitchenModel> KitchenModel::FromProto(const v1::KitchenCrfParams& proto) {
  if (proto.version() != 1)
    return absl::InvalidArgumentError(
        absl::StrCat("kitchen crf: unknown version ", proto.version()));
  auto h = Crf::FromProto(proto.horizontal());
  if (!h.ok())
    return absl::InvalidArgumentError(absl::StrCat("horizontal: ", h.status().message()));
  auto v = Crf::FromProto(proto.vertical());
  if (!v.ok()) return absl::InvalidArgumentError(absl::StrCat("vertical: ", v.status().message()));
  auto f = Crf::FromProto(proto.furniture());
  if (!f.ok()) return absl::InvalidArgumentError(absl::StrCat("furniture: ", f.status().message()));
  if (h->labels() != HorizontalLabels() || v->labels() != VerticalLabels() ||
      f->labels() != FurnitureLabels() || h->num_features() != kHorizontalFeatures ||
      v->num_features() != kVerticalFeatures || f->num_features() != kFurnitureFeatures)
    return absl::InvalidArgumentError("kitchen crf: the CRFs' labels or features do not match");
  auto options = MapOptions::FromParameters({proto.options().begin(), proto.options().end()});
  if (!options.ok()) return options.status();
  KitchenModel m(*std::move(h), *std::move(v), *std::move(f), *std::move(options));
  m.training_scans = static_cast<int>(proto.training_scans());
  m.training_regions = static_cast<int>(proto.training_regions());
  return m;
}

MapOptions ForSpacing(const MapOptions& options, double spacing, double* scale) {
  MapOptions o = options;
  double f = 1;
  if (o.sparse_spacing > 0 && spacing > o.sparse_spacing) {
    f = std::min(o.max_sparse_scale, spacing / o.sparse_spacing);
    o.planes.coarse_cell *= f;
    o.planes.coarse_distance *= f;
    o.planes.point_distance *= f;
    o.regions.min_leaf *= f;
    o.regions.stopper_depth = 0;  // Off.
  }
  if (scale) *scale = f;
  return o;
}

absl::StatusOr<Segmentation> Segment(const cloud::Points& points, const MapOptions& given,
                                     const CancelToken& cancel) {
  if (auto s = given.Validate(); !s.ok()) return s;
  Segmentation seg;
  auto t = Clock::now();
  if (given.sparse_spacing > 0) seg.spacing = PointSpacing(points);
  const MapOptions options = ForSpacing(given, seg.spacing, &seg.sparse_scale);
  auto planes = DecomposePlanes(points, options.planes, cancel);
  if (!planes.ok()) return planes.status();
  seg.planes = *std::move(planes);
  seg.seconds["planes"] = Since(t);
  t = Clock::now();
  auto regions = GrowRegions(points, seg.planes, options.regions, cancel);
  if (!regions.ok()) return regions.status();
  seg.regions =
      DropObliqueRegions(*std::move(regions), options.oblique_min_deg, options.oblique_max_deg);
  for (const Region& r : seg.regions) seg.geometry.push_back(Describe(points, r));
  // Off the planes for the fixtures: in no region (points a plane took but
  // region growing dropped, e.g. handles that happen to lie on another
  // front's infinite plane, count as off the planes).
  std::vector<uint8_t> in_region(points.size(), 0);
  for (const Region& r : seg.regions) {
    for (uint32_t i : r.points) in_region[i] = 1;
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!in_region[i] && points[i].allFinite()) seg.off_plane.push_back(static_cast<uint32_t>(i));
  }
  seg.seconds["regions"] = Since(t);
  return seg;
}

std::vector<Region> DropObliqueRegions(std::vector<Region> regions, double min_deg,
                                       double max_deg) {
  if (!(max_deg > min_deg)) return regions;
  // The direction most vertical points share (within 3 degrees, modulo 90).
  Eigen::Vector3f axis = Eigen::Vector3f::Zero();
  size_t best = 0;
  for (const Region& f : regions) {
    if (f.orientation != Orientation::kVertical) continue;
    size_t support = 0;
    for (const Region& g : regions) {
      if (g.orientation == Orientation::kVertical && FoldedAngleDeg(f.normal, g.normal) <= 3)
        support += g.points.size();
    }
    if (support > best) {
      best = support;
      axis = f.normal;
    }
  }
  if (best == 0) return regions;
  std::vector<Region> kept;
  for (Region& r : regions) {
    const bool oblique = r.orientation == Orientation::kVertical &&
                         FoldedAngleDeg(r.normal, axis) > min_deg &&
                         FoldedAngleDeg(r.normal, axis) <= max_deg;
    if (!oblique) kept.push_back(std::move(r));
  }
  return kept;
}

int MajorityClass(const Region& region, const std::vector<int32_t>& classes) {
  std::vector<int> count(MapClasses().size(), 0);
  for (uint32_t i : region.points) {
    const int c = i < classes.size() ? classes[i] : -1;
    if (c >= 0 && c < static_cast<int>(count.size())) ++count[c];
  }
  const auto it = std::max_element(count.begin(), count.end());
  return *it == 0 ? -1 : static_cast<int>(it - count.begin());
}

Eigen::Vector3f DominantNormal(const Segmentation& seg, const std::vector<int>& faces) {
  Eigen::Vector3f best = Eigen::Vector3f::UnitX();
  size_t best_score = 0;
  for (int f : faces) {
    size_t score = 0;
    for (int g : faces) {
      if (std::abs(seg.regions[f].normal.dot(seg.regions[g].normal)) > 0.9f)
        score += seg.regions[g].points.size();
    }
    if (score > best_score) {
      best_score = score;
      best = seg.regions[f].normal;
    }
  }
  return best;
}

absl::StatusOr<KitchenModel> TrainModel(const std::vector<TrainingScan>& scans,
                                        const MapOptions& options, const JobContext& job) {
  if (auto s = options.Validate(); !s.ok()) return s;
  if (scans.empty()) return absl::InvalidArgumentError("kitchen: no training scans");
  std::vector<CrfGraph> horizontal, vertical, furniture;
  int regions = 0;
  for (size_t k = 0; k < scans.size(); ++k) {
    const TrainingScan& scan = scans[k];
    if (scan.classes.size() != scan.points.size()) {
      return absl::InvalidArgumentError(absl::StrCat(
          scan.source, ": ", scan.classes.size(), " labels for ", scan.points.size(), " points"));
    }
    auto seg = Segment(scan.points, options, job.cancel);
    if (!seg.ok())
      return absl::Status(seg.status().code(),
                          absl::StrCat(scan.source, ": ", seg.status().message()));
    std::vector<std::string> truth(seg->regions.size());
    for (size_t r = 0; r < seg->regions.size(); ++r) {
      const int c = MajorityClass(seg->regions[r], scan.classes);
      truth[r] = c >= 0 ? MapClasses()[c] : "";
    }
    regions += static_cast<int>(seg->regions.size());
    std::vector<int> h, v;
    for (size_t r = 0; r < seg->regions.size(); ++r) {
      (seg->regions[r].orientation == Orientation::kHorizontal ? h : v)
          .push_back(static_cast<int>(r));
    }
    Stage hs = MakeStage(h, seg->regions, seg->geometry, options.neighbour_gap);
    for (int r : h) {
      hs.graph.features.push_back(HorizontalFeatures(seg->geometry[r]));
      hs.graph.labels.push_back(IndexOf(HorizontalLabels(), truth[r]));
    }
    horizontal.push_back(std::move(hs.graph));
    auto label_of = [&](size_t r) { return truth[r]; };
    const auto floor_z = LevelOf(seg->regions, seg->geometry, "floor", label_of);
    const auto ceiling_z = LevelOf(seg->regions, seg->geometry, "ceiling", label_of);
    if (floor_z && ceiling_z) {
      Stage vs = MakeStage(v, seg->regions, seg->geometry, options.neighbour_gap);
      std::vector<int> faces;
      for (int r : v) {
        vs.graph.features.push_back(VerticalFeatures(seg->geometry[r], *floor_z, *ceiling_z));
        const bool is_furniture = IndexOf(FurnitureLabels(), truth[r]) >= 0;
        vs.graph.labels.push_back(truth[r] == "wall" ? 0 : is_furniture ? 1 : -1);
        if (is_furniture) faces.push_back(r);
      }
      vertical.push_back(std::move(vs.graph));
      Stage fs = MakeStage(faces, seg->regions, seg->geometry, options.neighbour_gap);
      const Eigen::Vector3f dominant = DominantNormal(*seg, faces);
      for (int r : faces) {
        fs.graph.features.push_back(FixturesOf(scan.points, *seg, r, dominant, options).features);
        fs.graph.labels.push_back(IndexOf(FurnitureLabels(), truth[r]));
      }
      furniture.push_back(std::move(fs.graph));
    }
    job.Report("segmenting", 0.8 * static_cast<double>(k + 1) / scans.size(), scan.source);
  }
  if (vertical.empty())
    return absl::InvalidArgumentError(
        "kitchen: no training scan has both a floor and a ceiling region");
  auto h = Crf::Train(HorizontalLabels(), horizontal, options.crf, job.cancel);
  if (!h.ok())
    return absl::Status(h.status().code(), absl::StrCat("horizontal: ", h.status().message()));
  auto v = Crf::Train(VerticalLabels(), vertical, options.crf, job.cancel);
  if (!v.ok())
    return absl::Status(v.status().code(), absl::StrCat("vertical: ", v.status().message()));
  auto f = Crf::Train(FurnitureLabels(), furniture, options.crf, job.cancel);
  if (!f.ok())
    return absl::Status(f.status().code(), absl::StrCat("furniture: ", f.status().message()));
  job.Report("training", 1.0);
  KitchenModel model(*std::move(h), *std::move(v), *std::move(f), options);
  model.training_scans = static_cast<int>(scans.size());
  model.training_regions = regions;
  return model;
}

absl::StatusOr<SemanticMap> BuildMap(const KitchenModel& model, const cloud::Points& points,
                                     const CancelToken& cancel) {
  const MapOptions& o = model.options();
  auto seg = Segment(points, o, cancel);
  if (!seg.ok()) return seg.status();
  const auto start = Clock::now();
  SemanticMap map;
  map.seconds = seg->seconds;
  if (seg->sparse_scale > 1) {
    map.warnings.push_back(absl::StrFormat(
        "sparse scan (point spacing %.1f cm): plane distances, coarse cell and leaves scaled by "
        "%.2f, "
        "gap stoppers off",
        100 * seg->spacing, seg->sparse_scale));
  }
  for (size_t r = 0; r < seg->regions.size(); ++r) {
    MapRegion m;
    m.region = seg->regions[r];
    m.geometry = seg->geometry[r];
    m.level =
        m.region.orientation == Orientation::kHorizontal ? Level::kHorizontal : Level::kVertical;
    map.regions.push_back(std::move(m));
  }
  std::vector<int> h, v;
  for (size_t r = 0; r < map.regions.size(); ++r) {
    (map.regions[r].level == Level::kHorizontal ? h : v).push_back(static_cast<int>(r));
  }
  auto run = [&](Stage& stage, const Crf& crf,
                 const std::vector<std::string>& labels) -> absl::Status {
    if (stage.items.empty()) return absl::OkStatus();
    auto result = crf.Infer(stage.graph, o.crf);
    if (!result.ok()) return result.status();
    for (size_t k = 0; k < stage.items.size(); ++k) {
      MapRegion& m = map.regions[stage.items[k]];
      m.features = stage.graph.features[k];
      m.label = labels[result->labels[k]];
      m.confidence = result->confidence[k];
    }
    return absl::OkStatus();
  };
  Stage hs = MakeStage(h, seg->regions, seg->geometry, o.neighbour_gap);
  for (int r : h) hs.graph.features.push_back(HorizontalFeatures(seg->geometry[r]));
  if (auto s = run(hs, model.horizontal(), HorizontalLabels()); !s.ok()) return s;
  auto label_of = [&](size_t r) { return map.regions[r].label; };
  const auto floor_z = LevelOf(seg->regions, seg->geometry, "floor", label_of);
  const auto ceiling_z = LevelOf(seg->regions, seg->geometry, "ceiling", label_of);
  if (!floor_z || !ceiling_z) {
    map.warnings.push_back(
        absl::StrCat("no ", !floor_z ? "floor" : "ceiling", " among the ", h.size(),
                     " horizontal regions: the vertical features (Table II) need both, so the ",
                     v.size(), " vertical regions are left unlabeled"));
  } else {
    Stage vs = MakeStage(v, seg->regions, seg->geometry, o.neighbour_gap);
    for (int r : v)
      vs.graph.features.push_back(VerticalFeatures(seg->geometry[r], *floor_z, *ceiling_z));
    if (auto s = run(vs, model.vertical(), VerticalLabels()); !s.ok()) return s;
    std::vector<int> faces;
    for (int r : v) {
      if (map.regions[r].label == "furniture") faces.push_back(r);
    }
    Stage fs = MakeStage(faces, seg->regions, seg->geometry, o.neighbour_gap);
    std::vector<std::vector<DetectedFixture>> found;
    std::vector<RegionGeometry> rectangles;
    const Eigen::Vector3f dominant = DominantNormal(*seg, faces);
    for (int r : faces) {
      if (cancel.Cancelled()) return absl::CancelledError("kitchen map cancelled");
      FaceFixtures f = FixturesOf(points, *seg, r, dominant, o);
      fs.graph.features.push_back(f.features);
      found.push_back(std::move(f.fixtures));
      rectangles.push_back(f.rectangle);
    }
    if (auto s = run(fs, model.furniture(), FurnitureLabels()); !s.ok()) return s;
    for (size_t k = 0; k < faces.size(); ++k) {
      MapRegion& m = map.regions[faces[k]];
      m.level = Level::kFurniture;
      std::vector<const DetectedFixture*> on_face;
      for (auto& f : found[k]) {
        m.fixtures.push_back(static_cast<int>(map.fixtures.size()));
        map.fixtures.push_back(std::move(f));
      }
      for (int i : m.fixtures) on_face.push_back(&map.fixtures[i]);
      if (m.label == "cupboard" || m.label == "appliance") {
        auto hinge = EstimateHinge(rectangles[k], m.region.normal, on_face, faces[k], o.hinge_depth,
                                   o.hinge_along_handle != 0);
        if (hinge) {
          m.hinge = static_cast<int>(map.hinges.size());
          map.hinges.push_back(*std::move(hinge));
        }
      }
    }
  }
  map.point_labels.assign(points.size(), -1);
  map.point_confidence.assign(points.size(), 0);
  for (const MapRegion& m : map.regions) {
    const int c = m.label == "furniture" ? -1 : MapClassIndex(m.label);
    if (c < 0) continue;
    for (uint32_t i : m.region.points) {
      map.point_labels[i] = c;
      map.point_confidence[i] = static_cast<float>(m.confidence);
    }
  }
  for (const DetectedFixture& f : map.fixtures) {
    const int c = MapClassIndex(f.kind == DetectedFixture::Kind::kHandle ? "handle" : "knob");
    for (uint32_t i : f.points) {
      map.point_labels[i] = c;
      map.point_confidence[i] = 1;
    }
  }
  map.seconds["classification"] = Since(start);
  map.planes = std::move(seg->planes);
  return map;
}

}  // namespace percept::kitchen
