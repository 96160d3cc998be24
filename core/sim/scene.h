// Scene: what the virtual sensors (core/sim) look at. A scene is a list of
// surfaces - triangle meshes or point models placed in the world, each with
// a material and its ground truth (class label id and instance id) - plus
// the scene-level ground truth the sensors do not measure: the objects'
// classes, 6-DoF poses and boxes, fixtures (handles, knobs) and door hinges.
// World frame: metres, z up. Scenes of the library (scenes.h) are built
// through this API in a few lines each; RayCaster (ray_caster.h) turns a
// finished scene into an Embree acceleration structure.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/sim/mesh.h"

namespace percept::sim {

// A procedural colour pattern over world coordinates (textured floors,
// wood, tiles). `scale` is the pattern period in metres.
struct Texture {
  enum class Kind { kNone, kChecker, kStripes, kGrid, kNoise };
  Kind kind = Kind::kNone;
  Eigen::Vector3f color2{0, 0, 0};  // Second colour of the pattern, linear RGB [0, 1].
  double scale = 0.1;
};

struct Material {
  Eigen::Vector3f color{0.6f, 0.6f, 0.6f};  // Visible colour, linear RGB in [0, 1].
  Texture texture;
  // Diffuse reflectance at the range sensors' near-infrared wavelength,
  // [0, 1]: drives laser reflectance, TOF amplitude and Kinect dropouts.
  float reflectance = 0.5f;
  float temperature = 22.0f;  // Surface temperature, degrees Celsius (thermal camera).
  bool transparent = false;   // Glass: range sensors partly see through it.
  bool specular = false;      // Polished metal: low confidence, stray returns.

  // Colour at world point p (the texture evaluated there).
  Eigen::Vector3f ColorAt(const Eigen::Vector3f& p) const;
};

// Ground truth carried by every point a sensor returns from a surface.
struct Surface {
  Material material;
  int32_t label = 0;     // Class label id of the scene family (labels.h); 0 = none.
  int32_t instance = 0;  // Object instance id, unique in the scene; 0 = no object (stuff).
};

// A ground-truth object: a class, a 6-DoF pose and an oriented box.
struct Object {
  int32_t instance = 0;
  int32_t label = 0;
  std::string name;  // Class name, e.g. "window", "mug".
  // world <- object. The object frame of the library's objects has z up and
  // its origin at the bottom centre (standing objects) or the box centre.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d box_center = Eigen::Vector3d::Zero();  // Box centre in the object frame.
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();    // Box edge lengths, object axes.
  std::string kind;       // Sub-class or variant ("double", "roof", "hot", ...), may be empty.
  int32_t parent = 0;     // Instance this object is part of or stands on; 0 = none.
  float temperature = 0;  // Contents temperature where meaningful (tabletop), Celsius.

  // True when world point p lies inside the box grown by `margin` metres.
  bool Contains(const Eigen::Vector3d& p, double margin = 0) const;
};

// A handle or knob on a furniture front (kitchen paper, section V).
struct Fixture {
  enum class Kind { kHandle, kKnob };
  Kind kind = Kind::kHandle;
  int32_t instance = 0;  // The fixture's own instance id.
  int32_t parent = 0;    // The door, drawer or appliance it is mounted on.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // Centre, world.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     // Handle bar direction (unit).
  double length = 0;                                   // Handle length or knob diameter, m.
};

// The axis a door turns about and the side of its front it lies on.
struct Hinge {
  int32_t door = 0;  // Instance id of the door (cupboard, oven, dishwasher, fridge).
  std::string side;  // "left", "right" (seen from the front), "bottom" or "top".
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // A point on the axis, world.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // Unit direction.
};

class Scene {
 public:
  // A triangle mesh placed by `pose` (world <- mesh frame).
  struct MeshGeometry {
    Mesh mesh;  // World coordinates.
    Surface surface;
  };
  // A point model (e.g. a person captured by a depth camera) drawn as
  // spheres of `radius` metres.
  struct PointGeometry {
    std::vector<Eigen::Vector3f> points;  // World coordinates.
    float radius = 0.01f;
    Surface surface;
  };

  std::string family;                      // "facade", "tabletop", ...
  std::map<int32_t, std::string> classes;  // Label id -> class name of the family.
  float ambient_temperature = 22.0f;       // Celsius; the thermal camera's background.
  // Where the library suggests each kind of sensor stands (world <- sensor).
  // Laser frame: x forward, y left, z up. Camera frame: optical, x right,
  // y down, z forward.
  Eigen::Isometry3d laser_pose = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d camera_pose = Eigen::Isometry3d::Identity();

  std::vector<Object> objects;
  std::vector<Fixture> fixtures;
  std::vector<Hinge> hinges;

  // Adds a surface; returns its geometry id (the index the ray caster
  // reports). Meshes and point models share one id sequence.
  uint32_t AddMesh(const Mesh& mesh, const Eigen::Isometry3d& pose, const Surface& surface);
  uint32_t AddPoints(const std::vector<Eigen::Vector3f>& points, float radius,
                     const Eigen::Isometry3d& pose, const Surface& surface);
  // The next free instance id (1, 2, ...).
  int32_t NewInstance() { return ++last_instance_; }
  // Adds a ground-truth object and returns its instance id.
  int32_t AddObject(Object object);

  size_t num_geometries() const { return kinds_.size(); }
  const Surface& surface(uint32_t geometry) const;
  const std::vector<MeshGeometry>& meshes() const { return meshes_; }
  const std::vector<PointGeometry>& point_models() const { return point_models_; }
  // True when geometry id g is a point model, and its index in its list.
  bool IsPointModel(uint32_t g) const { return kinds_[g].first; }
  uint32_t IndexOf(uint32_t g) const { return kinds_[g].second; }
  // The object with this instance id, or nullptr.
  const Object* FindObject(int32_t instance) const;
  // Bounds of every surface.
  Eigen::AlignedBox3d Bounds() const;

 private:
  std::vector<MeshGeometry> meshes_;
  std::vector<PointGeometry> point_models_;
  std::vector<std::pair<bool, uint32_t>> kinds_;  // Per geometry id: point model?, index.
  int32_t last_instance_ = 0;
};

// Points on the surfaces of one object instance, in the object's frame
// (Object::pose inverted): uniform over its meshes' area at about one point
// per spacing^2 (so neighbours lie about `spacing` metres apart), plus the
// points of its point models. A model database of the simulator's objects
// (e.g. the point models core/localize matches) without scanning them.
// Hidden faces (undersides, faces inside touching parts) are included.
// Empty for an unknown instance; `seed` fixes the draw.
std::vector<Eigen::Vector3f> SampleObjectSurface(const Scene& scene, int32_t instance,
                                                 double spacing, uint64_t seed = 1);

}  // namespace percept::sim
