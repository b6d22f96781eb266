#include "semfield/geometry/segment_shadows.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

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
  // The probes (one stratum of each 2 × 2 block) come first, then the rest, each group in
  // blocks of 4 polar × 4 azimuth strata: a point sampled alone fills a packet with one block.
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
  const ShadowPoint point{p, n, random};
  double fraction = 0;
  OccludedFractions(scene, segment, {&point, 1}, offset, early_out, {&fraction, 1});
  return fraction;
}

void SegmentShadowSampler::OccludedFractions(const RayCaster& scene, int segment,
                                             std::span<const ShadowPoint> points, double offset,
                                             bool early_out, std::span<double> fractions) const {
  const int group = static_cast<int>(points.size());
  if (group > kMaxGroup || fractions.size() != points.size())
    throw std::invalid_argument("SegmentShadowSampler: at most kMaxGroup points, one result each");
  const int nu = strata_u_ * kSub, nv = strata_v_ * kSub;
  const Eigen::Vector3f* table = directions_.data() + static_cast<size_t>(segment) * nu * nv;
  const Eigen::AlignedBox3d& bounds = scene.MeshBounds();
  const float margin = static_cast<float>(offset);
  const Eigen::Vector3f lo = bounds.min().cast<float>().array() - margin;
  const Eigen::Vector3f hi = bounds.max().cast<float>().array() + margin;
  const bool has_mesh = !bounds.isEmpty();

  struct Point {
    Eigen::Vector3d origin;
    Eigen::Vector3f origin_f, normal_f;
    bool substrate;  // the substrate plane lies below the ray's start
    bool trace = true;
    double total = 0, hidden = 0, mesh_hidden = 0;  // hidden: by the substrate plane
    std::uint64_t bits = 0;
    int bits_left = 0;
  };
  std::array<Point, kMaxGroup> state;
  for (int g = 0; g < group; ++g) {
    Point& q = state[g];
    q.origin = points[g].position + offset * points[g].normal;
    q.origin_f = q.origin.cast<float>();
    q.normal_f = points[g].normal.cast<float>();
    q.substrate = scene.HasSubstrate() && q.origin.z() > 0;
  }

  constexpr int kPacket = RayCaster::kPacket;
  Eigen::Vector3d origin[kPacket];
  Eigen::Vector3f direction[kPacket];
  float t_max[kPacket], weight[kPacket];
  int owner[kPacket];
  bool occluded[kPacket];
  int count = 0;
  auto flush = [&] {
    scene.OccludedPacket(origin, direction, t_max, count, occluded);
    for (int r = 0; r < count; ++r)
      if (occluded[r]) state[owner[r]].mesh_hidden += weight[r];
    count = 0;
  };
  // Strata outer, points inner: each point still sees its strata, jitter and sums in the
  // order of order_, so the results do not depend on the grouping.
  for (int k = 0; k < static_cast<int>(order_.size()); ++k) {
    if (k == probes_ && early_out) {
      if (count) flush();
      for (int g = 0; g < group; ++g)  // no probe hit the mesh: the rest are taken as clear
        state[g].trace = state[g].mesh_hidden > 0;
    }
    const auto [i, j] = order_[k];
    for (int g = 0; g < group; ++g) {
      Point& q = state[g];
      if (q.bits_left < 6) {
        q.bits =
            counter_random::Hash(points[g].random, static_cast<std::uint64_t>(i * strata_v_ + j));
        q.bits_left = 64;
      }
      const int su = static_cast<int>(q.bits & 7), sv = static_cast<int>((q.bits >> 3) & 7);
      q.bits >>= 6;
      q.bits_left -= 6;
      const Eigen::Vector3f& d = table[(i * kSub + su) * nv + j * kSub + sv];
      const float w = d.dot(q.normal_f);
      if (w <= 0) continue;
      q.total += w;
      if (q.substrate && d.z() < 0) {  // toward the substrate plane: it always hides the ray
        q.hidden += w;
        continue;
      }
      const float exit = has_mesh ? BoxExit(q.origin_f, d, lo, hi) : -1.0f;
      if (exit < 0 || !q.trace) continue;  // cannot reach the specimen (or early out)
      origin[count] = q.origin;
      direction[count] = d;
      t_max[count] = exit;
      weight[count] = w;
      owner[count] = g;
      if (++count == kPacket) flush();
    }
  }
  if (count) flush();
  for (int g = 0; g < group; ++g) {
    const Point& q = state[g];
    fractions[g] = q.total > 0 ? (q.hidden + q.mesh_hidden) / q.total : 0.0;
  }
}

}  // namespace semfield
