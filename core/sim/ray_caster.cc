#include "core/sim/ray_caster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cstring>
#include <thread>

#include "absl/strings/str_cat.h"

namespace percept::sim {
namespace {

constexpr size_t kStream = 256;  // Rays per rtcIntersect1M call.

RTCDevice SharedDevice() {
  static RTCDevice device = rtcNewDevice("verbose=0");
  return device;
}

void AttachMesh(RTCDevice device, RTCScene scene, const Mesh& mesh, uint32_t id) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    std::memcpy(v + 3 * i, mesh.vertices[i].data(), 12);
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) t[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
  }
  rtcCommitGeometry(g);
  rtcAttachGeometryByID(scene, g, id);
  rtcReleaseGeometry(g);
}

void AttachPoints(RTCDevice device, RTCScene scene, const Scene::PointGeometry& model,
                  uint32_t id) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), model.points.size()));
  for (size_t i = 0; i < model.points.size(); ++i) {
    std::memcpy(v + 4 * i, model.points[i].data(), 12);
    v[4 * i + 3] = model.radius;
  }
  rtcCommitGeometry(g);
  rtcAttachGeometryByID(scene, g, id);
  rtcReleaseGeometry(g);
}

void ToEmbree(const Ray& ray, RTCRayHit* rh) {
  rh->ray.org_x = ray.origin.x();
  rh->ray.org_y = ray.origin.y();
  rh->ray.org_z = ray.origin.z();
  rh->ray.dir_x = ray.direction.x();
  rh->ray.dir_y = ray.direction.y();
  rh->ray.dir_z = ray.direction.z();
  rh->ray.tnear = ray.tnear;
  rh->ray.tfar = ray.tfar;
  rh->ray.time = 0;
  rh->ray.mask = 0xFFFFFFFF;
  rh->ray.id = 0;
  rh->ray.flags = 0;
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

Hit FromEmbree(const RTCRayHit& rh) {
  Hit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.t = rh.ray.tfar;
  hit.geometry = rh.hit.geomID;
  Eigen::Vector3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  const Eigen::Vector3f d(rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z);
  n.normalize();
  hit.normal = n.dot(d) > 0 ? -n : n;
  return hit;
}

}  // namespace

struct RayCaster::Impl {
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }
};

absl::StatusOr<std::unique_ptr<RayCaster>> RayCaster::Create(const Scene& scene) {
  RTCDevice device = SharedDevice();
  if (!device) {
    return absl::InternalError(
        absl::StrCat("Embree device creation failed (error ", rtcGetDeviceError(nullptr), ")"));
  }
  auto impl = std::make_unique<Impl>();
  impl->scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);
  for (uint32_t id = 0; id < scene.num_geometries(); ++id) {
    const uint32_t index = scene.IndexOf(id);
    if (scene.IsPointModel(id)) {
      AttachPoints(device, impl->scene, scene.point_models()[index], id);
    } else {
      AttachMesh(device, impl->scene, scene.meshes()[index].mesh, id);
    }
  }
  rtcCommitScene(impl->scene);
  if (RTCError e = rtcGetDeviceError(device); e != RTC_ERROR_NONE) {
    return absl::InternalError(absl::StrCat("Embree scene build failed (error ", e, ")"));
  }
  return std::unique_ptr<RayCaster>(new RayCaster(scene, std::move(impl)));
}

RayCaster::RayCaster(const Scene& scene, std::unique_ptr<Impl> impl)
    : scene_(scene), impl_(std::move(impl)) {}

RayCaster::~RayCaster() = default;

Hit RayCaster::Cast(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  ToEmbree(ray, &rh);
  rtcIntersect1(impl_->scene, &context, &rh);
  return FromEmbree(rh);
}

void RayCaster::CastAll(const std::vector<Ray>& rays, std::vector<Hit>* hits, int threads) const {
  hits->resize(rays.size());
  ParallelFor(rays.size(), threads, [&](size_t begin, size_t end) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    std::vector<RTCRayHit> stream(kStream);
    for (size_t i = begin; i < end; i += kStream) {
      const size_t n = std::min(kStream, end - i);
      for (size_t k = 0; k < n; ++k) ToEmbree(rays[i + k], &stream[k]);
      rtcIntersect1M(impl_->scene, &context, stream.data(), static_cast<unsigned>(n),
                     sizeof(RTCRayHit));
      for (size_t k = 0; k < n; ++k) (*hits)[i + k] = FromEmbree(stream[k]);
    }
  });
}

void RayCaster::CastEach(size_t n, int threads, const std::function<Ray(size_t)>& make,
                         const std::function<void(size_t, const Ray&, const Hit&)>& visit) const {
  ParallelFor(n, threads, [&](size_t begin, size_t end) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    std::vector<RTCRayHit> stream(kStream);
    std::vector<Ray> rays(kStream);
    for (size_t i = begin; i < end; i += kStream) {
      const size_t m = std::min(kStream, end - i);
      for (size_t k = 0; k < m; ++k) {
        rays[k] = make(i + k);
        ToEmbree(rays[k], &stream[k]);
      }
      rtcIntersect1M(impl_->scene, &context, stream.data(), static_cast<unsigned>(m),
                     sizeof(RTCRayHit));
      for (size_t k = 0; k < m; ++k) visit(i + k, rays[k], FromEmbree(stream[k]));
    }
  });
}

void ParallelFor(size_t n, int threads, const std::function<void(size_t, size_t)>& fn) {
  size_t workers = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  workers = std::min(workers, std::max<size_t>(1, n));
  if (workers <= 1) {
    fn(0, n);
    return;
  }
  std::vector<std::thread> pool;
  const size_t chunk = (n + workers - 1) / workers;
  for (size_t w = 1; w < workers; ++w) {
    const size_t begin = std::min(n, w * chunk), end = std::min(n, begin + chunk);
    pool.emplace_back([&fn, begin, end] { fn(begin, end); });
  }
  fn(0, std::min(n, chunk));
  for (std::thread& t : pool) t.join();
}

}  // namespace percept::sim
