#include "semfield/geometry/ray_caster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>

namespace semfield {

struct RayCaster::Embree {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;            // robust: primary rays
  RTCScene occlusion_scene = nullptr;  // fast: shadow rays, built on first use
  std::once_flag occlusion_built;
  // Embree's shared buffers: xyz per vertex (plus the padding Embree may read past the
  // last one) and the triangles' vertex indices.
  std::vector<float> vertices;
  std::vector<unsigned> indices;
  ~Embree() {
    if (scene) rtcReleaseScene(scene);
    if (occlusion_scene) rtcReleaseScene(occlusion_scene);
    if (device) rtcReleaseDevice(device);
  }
  RTCScene Build(RTCSceneFlags flags) const {
    RTCScene built = rtcNewScene(device);
    rtcSetSceneFlags(built, flags);
    rtcSetSceneBuildQuality(built, RTC_BUILD_QUALITY_HIGH);
    if (!indices.empty()) {
      RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                 vertices.data(), 0, 3 * sizeof(float), vertices.size() / 3 - 1);
      rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                 indices.data(), 0, 3 * sizeof(unsigned), indices.size() / 3);
      rtcCommitGeometry(geometry);
      rtcAttachGeometry(built, geometry);
      rtcReleaseGeometry(geometry);
    }
    rtcCommitScene(built);
    return built;
  }
};

RayCaster::RayCaster(const TriangleMesh& mesh, bool substrate)
    : embree_(std::make_unique<Embree>()),
      vertices_(mesh.vertices),
      triangles_(mesh.triangles),
      substrate_(substrate) {
  for (const Eigen::Vector3d& v : vertices_) bounds_.extend(v);
  normals_.reserve(triangles_.size());
  for (const Eigen::Vector3i& t : triangles_) {
    const Eigen::Vector3d n =
        (vertices_[t[1]] - vertices_[t[0]]).cross(vertices_[t[2]] - vertices_[t[0]]);
    normals_.push_back(n.norm() > 0 ? n.normalized() : Eigen::Vector3d::UnitZ());
  }
  embree_->device = rtcNewDevice(nullptr);
  if (!embree_->device)
    throw std::runtime_error("Embree: cannot create a device (error " +
                             std::to_string(rtcGetDeviceError(nullptr)) + ")");
  embree_->vertices.reserve(3 * vertices_.size() + 3);
  for (const Eigen::Vector3d& v : vertices_)
    for (int a = 0; a < 3; ++a) embree_->vertices.push_back(static_cast<float>(v[a]));
  embree_->vertices.insert(embree_->vertices.end(), 3, 0.0f);
  embree_->indices.reserve(3 * triangles_.size());
  for (const Eigen::Vector3i& t : triangles_)
    for (int a = 0; a < 3; ++a) embree_->indices.push_back(static_cast<unsigned>(t[a]));
  // Robust mode: primary rays through shared edges and vertices never slip between
  // triangles, which depth maps and the inside/outside counting of the coarse geometry rely
  // on. Shadow rays use a second, non-robust BVH: faster, and a slip there is one
  // Monte Carlo ray in ~10⁷ counted as unhidden (bench/README.md "Simulator").
  // The context filter lets AllHits see every triangle along a ray.
  embree_->scene = embree_->Build(
      static_cast<RTCSceneFlags>(RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION));
}

RayCaster::~RayCaster() = default;

namespace {

// AllHits' context: Embree hands the filter a pointer to `context`, its first member.
struct HitCollector {
  RTCIntersectContext context;
  std::vector<std::pair<float, unsigned>>* hits;
};

// Records every candidate hit and rejects it, so that the traversal goes on past it.
void CollectHit(const RTCFilterFunctionNArguments* args) {
  const auto* collector = reinterpret_cast<const HitCollector*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    collector->hits->emplace_back(RTCRayN_tfar(args->ray, args->N, i),
                                  RTCHitN_primID(args->hit, args->N, i));
    args->valid[i] = 0;
  }
}

RTCRayHit EmbreeRay(const Ray& ray, double t_min, double t_max) {
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(ray.origin.x());
  rh.ray.org_y = static_cast<float>(ray.origin.y());
  rh.ray.org_z = static_cast<float>(ray.origin.z());
  rh.ray.dir_x = static_cast<float>(ray.direction.x());
  rh.ray.dir_y = static_cast<float>(ray.direction.y());
  rh.ray.dir_z = static_cast<float>(ray.direction.z());
  rh.ray.tnear = static_cast<float>(t_min);
  rh.ray.tfar =
      std::isfinite(t_max) ? static_cast<float>(t_max) : std::numeric_limits<float>::infinity();
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

// Ray parameter where origin + t·direction meets the plane z = 0, or +∞.
double SubstrateDistance(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
  if (!(direction.z() < 0) || !(origin.z() > 0)) return std::numeric_limits<double>::infinity();
  return -origin.z() / direction.z();
}

}  // namespace

RayHit RayCaster::Intersect(const Ray& ray, double t_min, double t_max) const {
  RayHit hit;
  double best = t_max;
  if (substrate_) {
    const double t = SubstrateDistance(ray.origin, ray.direction);
    if (t > t_min && t < best) {
      best = t;
      hit.triangle = RayHit::kSubstrate;
      hit.normal = Eigen::Vector3d::UnitZ();
    }
  }
  if (!triangles_.empty()) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh = EmbreeRay(ray, t_min, best);
    rtcIntersect1(embree_->scene, &context, &rh);
    // Embree only reports hits before the substrate's distance.
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      hit = TriangleHit(ray, static_cast<int>(rh.hit.primID), rh.ray.tfar, t_min);
      best = hit.t;
    }
  }
  hit.t = best;
  return hit;
}

RayHit RayCaster::TriangleHit(const Ray& ray, int triangle, float t_embree, double t_min) const {
  const Eigen::Vector3d& n = normals_[triangle];
  const double along = ray.direction.dot(n);
  // Refine in double: the plane of the hit triangle.
  double t = t_embree;
  if (std::abs(along) > 1e-12) t = (vertices_[triangles_[triangle][0]] - ray.origin).dot(n) / along;
  if (!(t > t_min)) t = t_embree;
  RayHit hit;
  hit.t = t;
  hit.triangle = triangle;
  hit.normal = along <= 0 ? n : Eigen::Vector3d(-n);
  return hit;
}

std::vector<RayHit> RayCaster::AllHits(const Ray& ray, double t_min, double t_max) const {
  std::vector<RayHit> hits;
  if (triangles_.empty()) return hits;
  std::vector<std::pair<float, unsigned>> found;
  HitCollector collector{{}, &found};
  rtcInitIntersectContext(&collector.context);
  collector.context.filter = CollectHit;
  RTCRayHit rh = EmbreeRay(ray, t_min, t_max);
  rtcIntersect1(embree_->scene, &collector.context, &rh);
  hits.reserve(found.size());
  for (const auto& [t, triangle] : found)
    hits.push_back(TriangleHit(ray, static_cast<int>(triangle), t, t_min));
  std::sort(hits.begin(), hits.end(), [](const RayHit& a, const RayHit& b) {
    return a.t < b.t || (a.t == b.t && a.triangle < b.triangle);
  });
  return hits;
}

void RayCaster::OccludedPacket(const Eigen::Vector3d* origins, const Eigen::Vector3f* directions,
                               const float* t_max, int count, bool* occluded) const {
  alignas(64) int valid[kPacket];
  alignas(64) RTCRay16 rays;
  bool any = false;
  for (int k = 0; k < kPacket; ++k) {
    valid[k] = k < count ? -1 : 0;
    if (k >= count) continue;
    occluded[k] = false;
    const Eigen::Vector3d& origin = origins[k];
    if (substrate_ && SubstrateDistance(origin, directions[k].cast<double>()) < t_max[k]) {
      occluded[k] = true;
      valid[k] = 0;
      continue;
    }
    any = true;
    rays.org_x[k] = static_cast<float>(origin.x());
    rays.org_y[k] = static_cast<float>(origin.y());
    rays.org_z[k] = static_cast<float>(origin.z());
    rays.dir_x[k] = directions[k].x();
    rays.dir_y[k] = directions[k].y();
    rays.dir_z[k] = directions[k].z();
    rays.tnear[k] = 0;
    rays.tfar[k] = t_max[k];
    rays.time[k] = 0;
    rays.mask[k] = 0xFFFFFFFFu;
    rays.id[k] = k;
    rays.flags[k] = 0;
  }
  if (!any || triangles_.empty()) return;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  std::call_once(embree_->occlusion_built,
                 [this] { embree_->occlusion_scene = embree_->Build(RTC_SCENE_FLAG_NONE); });
  rtcOccluded16(valid, embree_->occlusion_scene, &context, &rays);
  for (int k = 0; k < count; ++k)
    if (valid[k] && rays.tfar[k] < 0) occluded[k] = true;
}

}  // namespace semfield
