#include "semfield/geometry/segment_shadows.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "semfield/core/counter_random.h"
#include "semfield/core/error.h"

namespace semfield {

SegmentShadowSampler::SegmentShadowSampler(const DetectorGeometry& detector,
                                           const Eigen::Matrix3d& R_w2c, int rays_per_segment) {
  detector.Check("detector.");
  if (rays_per_segment < 1) ThrowSettingError("shadow_rays", "must be >= 1");
  strata_u_ = std::max(1, static_cast<int>(std::floor(std::sqrt(rays_per_segment))));
  strata_v_ = std::max(1, rays_per_segment / strata_u_);
  segments_ = detector.SegmentCount();
  const int nu = strata_u_ * kSub, nv = strata_v_ * kSub;
  directions_.resize(static_cast<size_t>(segments_) * nu * nv);
  // §6 camera frame → world: n_world = Rᵀ·diag(1, −1, −1)·m.
  const Eigen::Matrix3d to_world = R_w2c.transpose() * Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (int s = 0; s < segments_; ++s)
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < nv; ++j)
        directions_[(static_cast<size_t>(s) * nu + i) * nv + j] =
            (to_world * detector.SegmentDirection(s, (i + 0.5) / nu, (j + 0.5) / nv)).cast<float>();
  // The probes (one stratum of each 2 × 2 block) come first, then the rest; within each
  // group, packets of 16 neighbouring strata (4 polar × 4 azimuth) share their BVH walk.
  for (bool probe : {true, false}) {
    const int step = probe ? 2 : 1;
    for (int bi = 0; bi < strata_u_; bi += 4 * step)
      for (int bj = 0; bj < strata_v_; bj += 4 * step)
        for (int i = bi; i < std::min(bi + 4 * step, strata_u_); i += step)
          for (int j = bj; j < std::min(bj + 4 * step, strata_v_); j += step)
            if ((i % 2 == 0 && j % 2 == 0) == probe) order_.emplace_back(i, j);
    if (probe) probes_ = static_cast<int>(order_.size());
  }
}

namespace {

// Exit distance of a ray from the box, or a negative value if it misses.
float BoxExit(const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Eigen::Vector3f& lo,
              const Eigen::Vector3f& hi) {
  float t0 = 0, t1 = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.0f / d[a];
    float near = (lo[a] - o[a]) * inv, far = (hi[a] - o[a]) * inv;
    if (near > far) std::swap(near, far);
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
    if (t0 > t1) return -1;
  }
  return t1;
}

}  // namespace

double SegmentShadowSampler::OccludedFraction(const RayCaster& scene, int segment,
                                              const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                                              std::uint64_t random, double offset,
                                              bool early_out) const {
  const int nu = strata_u_ * kSub, nv = strata_v_ * kSub;
  const Eigen::Vector3f* table = directions_.data() + static_cast<size_t>(segment) * nu * nv;
  const Eigen::Vector3d origin = p + offset * n;
  const Eigen::Vector3f of = origin.cast<float>(), nf = n.cast<float>();
  const Eigen::AlignedBox3d& bounds = scene.MeshBounds();
  const float margin = static_cast<float>(offset);
  const Eigen::Vector3f lo = bounds.min().cast<float>().array() - margin;
  const Eigen::Vector3f hi = bounds.max().cast<float>().array() + margin;
  const bool substrate = scene.HasSubstrate() && origin.z() > 0;
  const bool has_mesh = !bounds.isEmpty();

  double total = 0, hidden = 0, mesh_hidden = 0;  // hidden: by the substrate plane
  bool trace = true;
  constexpr int kPacket = RayCaster::kPacket;
  Eigen::Vector3f packet[kPacket];
  float t_max[kPacket], weight[kPacket];
  bool occluded[kPacket];
  int count = 0;
  auto flush = [&] {
    scene.OccludedPacket(origin, packet, t_max, count, occluded);
    for (int k = 0; k < count; ++k)
      if (occluded[k]) mesh_hidden += weight[k];
    count = 0;
  };
  std::uint64_t bits = 0;
  int bits_left = 0;
  for (int k = 0; k < static_cast<int>(order_.size()); ++k) {
    if (k == probes_ && early_out) {
      flush();
      trace = mesh_hidden > 0;  // no probe hit the mesh: the rest are taken as clear of it
    }
    const auto [i, j] = order_[k];
    if (bits_left < 6) {
      bits = counter_random::Hash(random, static_cast<std::uint64_t>(i * strata_v_ + j));
      bits_left = 64;
    }
    const int su = static_cast<int>(bits & 7), sv = static_cast<int>((bits >> 3) & 7);
    bits >>= 6;
    bits_left -= 6;
    const Eigen::Vector3f& d = table[(i * kSub + su) * nv + j * kSub + sv];
    const float w = d.dot(nf);
    if (w <= 0) continue;
    total += w;
    if (substrate && d.z() < 0) {  // toward the substrate plane: it always hides the ray
      hidden += w;
      continue;
    }
    const float exit = has_mesh ? BoxExit(of, d, lo, hi) : -1.0f;
    if (exit < 0 || !trace) continue;  // cannot reach the specimen (or early out)
    packet[count] = d;
    t_max[count] = exit;
    weight[count] = w;
    if (++count == kPacket) flush();
  }
  if (count) flush();
  return total > 0 ? (hidden + mesh_hidden) / total : 0.0;
}

}  // namespace semfield
