#pragma once
// Soft BSE shadows (SPEC §9): the fraction o_i(p) of segment i's directions, weighted by
// their cosine to the surface normal, that the specimen hides from surface point p.
// Directions are drawn stratified over the segment (uniform in solid angle); each of the
// nu × nv strata gets one direction, jittered within its stratum per pixel.
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "semfield/geometry/ray_caster.h"
#include "semfield/physics/detector.h"

namespace semfield {

// A surface point whose shadows are sampled: world position, unit normal, and the random
// stream that selects its jitter.
struct ShadowPoint {
  Eigen::Vector3d position;
  Eigen::Vector3d normal;
  std::uint64_t random = 0;
};

class SegmentShadowSampler {
 public:
  // rays_per_segment is rounded down to nu × nv strata with nu = ⌊√n⌋ (64 → 8 × 8).
  SegmentShadowSampler(const DetectorGeometry& detector, const Eigen::Matrix3d& R_w2c,
                       int rays_per_segment);

  int RaysPerSegment() const { return strata_u_ * strata_v_; }

  // o_i ∈ [0, 1] at p (world) with unit normal n. Directions below the local horizon carry
  // no weight (the forward model's cosine), so they are not counted as occluded; o = 0 when
  // the whole segment is below the horizon. `random` selects the jitter. Rays start at
  // p + offset·n; only rays that can reach the mesh's bounds are traced.
  // early_out: the probes (one stratum in each 2 × 2 block, 16 of 64) are traced first and,
  // if the mesh hides none, the other rays are not traced against the mesh (the substrate
  // plane still counts). Faster, but it misses occluders that fall between the probes (a
  // bias toward less shadow where the mesh hides little); otherwise identical.
  double OccludedFraction(const RayCaster& scene, int segment, const Eigen::Vector3d& p,
                          const Eigen::Vector3d& n, std::uint64_t random, double offset,
                          bool early_out = false) const;
  // The same for up to kMaxGroup neighbouring points (a tile of pixels), with results
  // identical to OccludedFraction point by point. The group's rays through one stratum are
  // traced together: near-parallel rays from nearby origins share their BVH walk, where one
  // point's rays fan out over the whole segment and part ways after a few nodes.
  static constexpr int kMaxGroup = RayCaster::kPacket;
  void OccludedFractions(const RayCaster& scene, int segment, std::span<const ShadowPoint> points,
                         double offset, bool early_out, std::span<double> fractions) const;

 private:
  // The jitter picks one of kSub × kSub precomputed positions inside each stratum: the
  // trigonometry runs once per view instead of once per ray.
  static constexpr int kSub = 8;
  int strata_u_, strata_v_;
  int segments_;
  // [segment][u·kSub + su][v·kSub + sv], world frame.
  std::vector<Eigen::Vector3f> directions_;
  std::vector<std::pair<int, int>> order_;  // strata (u, v) in the order they are traced
  int probes_ = 0;                          // order_[0, probes_) are the early-out probes
};

}  // namespace semfield
