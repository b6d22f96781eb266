#include "semfield/sim/ray_caster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace semfield {

struct RayCaster::Embree {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Embree() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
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
  embree_->scene = rtcNewScene(embree_->device);
  // Robust mode: rays through shared edges and vertices never slip between triangles, which
  // the inside/outside counting of the coarse geometry relies on.
  rtcSetSceneFlags(embree_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(embree_->scene, RTC_BUILD_QUALITY_HIGH);
  if (!triangles_.empty()) {
    RTCGeometry geometry = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertex = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               vertices_.size()));
    auto* index = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), triangles_.size()));
    for (size_t i = 0; i < vertices_.size(); ++i)
      for (int a = 0; a < 3; ++a) vertex[3 * i + a] = static_cast<float>(vertices_[i][a]);
    for (size_t i = 0; i < triangles_.size(); ++i)
      for (int a = 0; a < 3; ++a) index[3 * i + a] = static_cast<unsigned>(triangles_[i][a]);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(embree_->scene, geometry);
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(embree_->scene);
}

RayCaster::~RayCaster() = default;

namespace {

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
    RTCRayHit rh;
    rh.ray.org_x = static_cast<float>(ray.origin.x());
    rh.ray.org_y = static_cast<float>(ray.origin.y());
    rh.ray.org_z = static_cast<float>(ray.origin.z());
    rh.ray.dir_x = static_cast<float>(ray.direction.x());
    rh.ray.dir_y = static_cast<float>(ray.direction.y());
    rh.ray.dir_z = static_cast<float>(ray.direction.z());
    rh.ray.tnear = static_cast<float>(t_min);
    rh.ray.tfar =
        std::isfinite(best) ? static_cast<float>(best) : std::numeric_limits<float>::infinity();
    rh.ray.time = 0;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(embree_->scene, &context, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      const int triangle = static_cast<int>(rh.hit.primID);
      const Eigen::Vector3d& n = normals_[triangle];
      const double along = ray.direction.dot(n);
      // Refine in double: the plane of the hit triangle.
      double t = rh.ray.tfar;
      if (std::abs(along) > 1e-12)
        t = (vertices_[triangles_[triangle][0]] - ray.origin).dot(n) / along;
      if (!(t > t_min)) t = rh.ray.tfar;
      // Embree only reports hits before the substrate's distance.
      best = t;
      hit.triangle = triangle;
      hit.normal = along <= 0 ? n : Eigen::Vector3d(-n);
    }
  }
  hit.t = best;
  return hit;
}

void RayCaster::Occluded8(const Eigen::Vector3d& origin, const Eigen::Vector3f* directions,
                          const float* t_max, const bool* active, int count, bool* occluded) const {
  alignas(32) int valid[8];
  alignas(32) RTCRay8 rays;
  bool any = false;
  for (int k = 0; k < 8; ++k) {
    const bool on = k < count && active[k];
    valid[k] = on ? -1 : 0;
    if (k < count) occluded[k] = false;
    if (!on) continue;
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
  rtcOccluded8(valid, embree_->scene, &context, &rays);
  for (int k = 0; k < count; ++k)
    if (valid[k] && rays.tfar[k] < 0) occluded[k] = true;
}

}  // namespace semfield
