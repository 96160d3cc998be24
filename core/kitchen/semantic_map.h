// The Semantic 3D Object Map of a kitchen scan (kitchen CRF paper, Fig. 4):
// planar decomposition (planes.h), region growing (regions.h), level-1
// features and two CRFs (horizontal: floor / table / ceiling; vertical:
// wall / furniture, using the classified floor and ceiling), fixtures on
// the furniture faces (fixtures.h), level-2 features and the furniture CRF
// (cupboard / drawer / appliance / side), hinges (hinges.h). The model of
// the server's KITCHEN_CRF kind holds the three CRFs and the map options.
//
// Input: a registered cloud in metres with Z up. A scan without a floor or
// a ceiling cannot give the vertical features: its vertical regions stay
// unlabeled and SemanticMap::warnings says why.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/base/job_context.h"
#include "core/cloud/point_cloud.h"
#include "core/kitchen/crf.h"
#include "core/kitchen/features.h"
#include "core/kitchen/fixtures.h"
#include "core/kitchen/hinges.h"
#include "core/kitchen/planes.h"
#include "core/kitchen/regions.h"
#include "percept/v1/model.pb.h"

namespace percept::kitchen {

// The map's classes, in this order (point labels index it): floor, table,
// ceiling, wall, cupboard, drawer, appliance, side, handle, knob.
const std::vector<std::string>& MapClasses();
int MapClassIndex(const std::string& name);  // -1 when unknown.
// Labels of the three CRFs.
const std::vector<std::string>& HorizontalLabels();  // floor table ceiling
const std::vector<std::string>& VerticalLabels();    // wall furniture
const std::vector<std::string>& FurnitureLabels();   // cupboard drawer appliance side

struct MapOptions {
  PlaneOptions planes;
  RegionOptions regions;
  FixtureOptions fixtures;
  CrfOptions crf;
  double neighbour_gap = 0.05;  // Regions whose boxes are this close are CRF neighbours, metres.
  double hinge_depth = 0.02;    // Hinge axes behind the door face, metres.
  // 1: the hinge is on one of the two face edges parallel to the handle bar
  // (EstimateHinge's along_handle); 0: on any of the four (the paper).
  int hinge_along_handle = 1;
  double no_fixture_distance = 1.0;  // D_m of a face without fixtures, metres.
  // Sparse scans (a real room scan: 112 k points over 25 m). When a scan's
  // point spacing (PointSpacing, world_frame.h) exceeds sparse_spacing metres,
  // Segment scales the plane distances, the coarse cell and the smallest
  // region-growing leaf by
  // f = min(max_sparse_scale, spacing / sparse_spacing) and turns the gap
  // stoppers off: such a scan cannot see through the 4 mm gaps between
  // fronts, and its range noise puts a wall's own points behind it.
  // 0 disables.
  double sparse_spacing = 0.01;
  double max_sparse_scale = 3;
  // Oblique cuts (DropObliqueRegions): a kitchen's fronts, sides and walls
  // stand along two perpendicular directions. Sample consensus on the coarse
  // cells of parallel fronts at several depths (the fridge 5 cm proud of the
  // row, the wall cupboards 23 cm back) also finds planes a few degrees off
  // them that cut a thin sliver out of each front they cross (4-5 degrees:
  // 0.1-0.2 m wide, 1.8 m tall on a fridge). Segment drops the vertical
  // regions whose normal is more than oblique_min_deg and at most
  // oblique_max_deg (modulo 90) off the direction most vertical points share;
  // their points stay off the planes. max <= min disables.
  double oblique_min_deg = 3;
  double oblique_max_deg = 15;
  absl::Status Validate() const;
  // KEY=VALUE form (planes.coarse_cell, regions.stopper_radius, crf.l2, ...).
  std::map<std::string, std::string> ToParameters() const;
  static absl::StatusOr<MapOptions> FromParameters(const std::map<std::string, std::string>& p);
};

enum class Level : uint8_t { kHorizontal = 0, kVertical = 1, kFurniture = 2 };

struct MapRegion {
  Region region;
  RegionGeometry geometry;
  Level level = Level::kHorizontal;  // kFurniture once the vertical CRF says furniture.
  std::vector<double> features;      // Of its last level.
  std::string label;                 // Empty when unlabeled.
  double confidence = 0;
  std::vector<int> fixtures;  // Indices into SemanticMap::fixtures.
  int hinge = -1;             // Index into SemanticMap::hinges.
};

struct SemanticMap {
  std::vector<MapRegion> regions;
  std::vector<DetectedFixture> fixtures;
  std::vector<DetectedHinge> hinges;
  std::vector<int32_t> point_labels;  // Per cloud point: MapClasses index or -1.
  std::vector<float> point_confidence;
  std::vector<std::string> warnings;
  std::map<std::string, double> seconds;  // Stage -> wall seconds.
  PlaneDecomposition planes;
};

class KitchenModel {
 public:
  KitchenModel() = default;
  KitchenModel(Crf horizontal, Crf vertical, Crf furniture, MapOptions options)
      : horizontal_(std::move(horizontal)),
        vertical_(std::move(vertical)),
        furniture_(std::move(furniture)),
        options_(std::move(options)) {}
  const Crf& horizontal() const { return horizontal_; }
  const Crf& vertical() const { return vertical_; }
  const Crf& furniture() const { return furniture_; }
  const MapOptions& options() const { return options_; }
  int training_scans = 0, training_regions = 0;

  void ToProto(v1::KitchenCrfParams* proto) const;
  static absl::StatusOr<KitchenModel> FromProto(const v1::KitchenCrfParams& proto);

 private:
  Crf horizontal_, vertical_, furniture_;
  MapOptions options_;
};

// A training scan: points with a MapClasses index (or -1) per point.
struct TrainingScan {
  cloud::Points points;
  std::vector<int32_t> classes;
  std::string source;
};

// The geometric stages only (planes, regions, their geometry), shared by
// training and mapping.
struct Segmentation {
  double spacing = 0;       // Measured point spacing, metres (0: not measured).
  double sparse_scale = 1;  // The scale applied (1: a dense scan).
  PlaneDecomposition planes;
  std::vector<Region> regions;
  std::vector<RegionGeometry> geometry;
  std::vector<uint32_t> off_plane;
  std::map<std::string, double> seconds;
};
// The options Segment uses on a scan with point spacing `spacing` metres
// (see MapOptions::sparse_spacing); `scale` (optional) receives f.
MapOptions ForSpacing(const MapOptions& options, double spacing, double* scale = nullptr);

absl::StatusOr<Segmentation> Segment(const cloud::Points& points, const MapOptions& options,
                                     const CancelToken& cancel = {});

// The normal most of the faces' points share (within 25 degrees, either
// sign): the fronts' direction, for the `facing` feature (features.h).
// Unit X without faces. `faces`: indices into seg.regions.
Eigen::Vector3f DominantNormal(const Segmentation& seg, const std::vector<int>& faces);

// The regions less the vertical ones whose normal lies more than min_deg and
// at most max_deg off (modulo 90 degrees) the direction most vertical points
// share, within 3 degrees (see MapOptions::oblique_min_deg). Unchanged when
// max_deg <= min_deg or there is no vertical region.
std::vector<Region> DropObliqueRegions(std::vector<Region> regions, double min_deg, double max_deg);

// The majority MapClasses index of a region's points (-1 when none is labeled).
int MajorityClass(const Region& region, const std::vector<int32_t>& classes);

absl::StatusOr<KitchenModel> TrainModel(const std::vector<TrainingScan>& scans,
                                        const MapOptions& options, const JobContext& job = {});

absl::StatusOr<SemanticMap> BuildMap(const KitchenModel& model, const cloud::Points& points,
                                     const CancelToken& cancel = {});

}  // namespace percept::kitchen
