#pragma once
// Ray casting against a triangle mesh with Embree 3, optionally together with the flat
// substrate z = 0 (an exact plane, so that a substrate of any extent costs nothing).
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "semfield/core/camera.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

struct RayHit {
  static constexpr int kMiss = -1;
  static constexpr int kSubstrate = -2;
  double t = 0;                                      // distance along the (unit) ray direction
  int triangle = kMiss;                              // index into the mesh, or kMiss / kSubstrate
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit geometric normal, facing the ray

  bool Hit() const { return triangle != kMiss; }
};

class RayCaster {
 public:
  // Builds the BVH of a copy of the mesh; `substrate` adds the plane z = 0 (normal +z).
  RayCaster(const TriangleMesh& mesh, bool substrate);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Nearest hit with t in (t_min, t_max). The distance is refined in double precision on
  // the hit triangle, so depth maps are as exact as the mesh.
  RayHit Intersect(const Ray& ray, double t_min = 0.0,
                   double t_max = std::numeric_limits<double>::infinity()) const;
  // Every crossing of the ray with the mesh (not the substrate) with t in (t_min, t_max),
  // nearest first, each with its distance refined as Intersect's: where two parts touch, both
  // of their coincident triangles; where the ray passes through a shared edge or vertex, each
  // triangle there may give one.
  std::vector<RayHit> AllHits(const Ray& ray, double t_min, double t_max) const;
  // Occlusion of `count` ≤ kPacket rays (a packet: they share the BVH walk, which pays
  // when they run close and nearly parallel): occluded[k] tells whether the mesh or the
  // substrate lies on origins[k] + t·directions[k], t ∈ (0, t_max[k]).
  static constexpr int kPacket = 16;
  void OccludedPacket(const Eigen::Vector3d* origins, const Eigen::Vector3f* directions,
                      const float* t_max, int count, bool* occluded) const;

  // A triangle's vertex indices, as in the mesh.
  const Eigen::Vector3i& Triangle(int triangle) const { return triangles_[triangle]; }
  // Outward unit normal of a triangle (counter-clockwise seen from outside).
  const Eigen::Vector3d& TriangleNormal(int triangle) const { return normals_[triangle]; }
  // Bounds of the mesh (without the substrate).
  const Eigen::AlignedBox3d& MeshBounds() const { return bounds_; }
  bool HasSubstrate() const { return substrate_; }

 private:
  // The hit of `triangle` that Embree found at t_embree, its distance refined in double.
  RayHit TriangleHit(const Ray& ray, int triangle, float t_embree, double t_min) const;

  struct Embree;
  std::unique_ptr<Embree> embree_;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Eigen::Vector3i> triangles_;
  std::vector<Eigen::Vector3d> normals_;
  Eigen::AlignedBox3d bounds_;
  bool substrate_;
};

}  // namespace semfield
