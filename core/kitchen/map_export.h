// The semantic map's outside forms (kitchen CRF paper, sections III and
// VII): the wire message (regions with plane and oriented box, fixtures,
// hinges, one decoupled triangle mesh per region - the Triangulated Surface
// Map), JSON, and an SDF model a simulator (Gazebo) loads: the static
// structure (floor, walls, ceiling, tables, sides) as one base link of
// boxes, every door a link on a revolute joint at its hinge, every drawer a
// link on a prismatic joint along its normal.
//
// Meshes: each region's occupied leaves (regions.h) on its plane, two
// triangles per leaf, corners shared.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "core/kitchen/semantic_map.h"
#include "percept/v1/perception.pb.h"

namespace percept::kitchen {

v1::Mesh RegionMesh(const MapRegion& region, const cloud::Points& points);
// The wire form; region ids are indices into map.regions, labels MapClasses
// indices (-1: unlabeled).
void ToProto(const SemanticMap& map, const cloud::Points& points, v1::SemanticMap* proto);

// From the wire form, with the model's class names: JSON (regions without
// their point indices), SDF, and a folder DIR/map.json, DIR/map.sdf,
// DIR/meshes/region_<id>_<label>.ply (ASCII PLY); DIR is created.
nlohmann::json ToJson(const v1::SemanticMap& map, const std::vector<std::string>& classes);
std::string ToSdf(const v1::SemanticMap& map, const std::vector<std::string>& classes,
                  const std::string& model_name);
absl::Status WriteMap(const v1::SemanticMap& map, const std::vector<std::string>& classes,
                      const std::string& dir);

}  // namespace percept::kitchen
