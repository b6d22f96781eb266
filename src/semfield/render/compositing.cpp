#include "semfield/render/compositing.h"

#include <vector>

#include "semfield/render/neus.h"

namespace semfield {
namespace {

// ‖∇f‖ below this is treated as this, so that a vanishing gradient (possible early in
// training) gives a finite normal instead of NaN.
template <typename Scalar>
constexpr Scalar kMinGradientNorm = Scalar(1e-8);

template <typename Scalar>
using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

template <typename Scalar>
Vec3<Scalar> Gradient(const RaySamplesView<Scalar>& s, int k) {
  return {s.gradient[3 * k], s.gradient[3 * k + 1], s.gradient[3 * k + 2]};
}

}  // namespace

template <typename Scalar>
Vec3<Scalar> RayComposite<Scalar>::Normal() const {
  const Scalar norm = normal_sum.norm();
  return norm > 0 ? Vec3<Scalar>(normal_sum / norm) : Vec3<Scalar>::Zero();
}

template <typename Scalar>
RayComposite<Scalar> CompositeRay(const RaySamplesView<Scalar>& samples,
                                  const Vec3<Scalar>& direction, const NeusSettings& neus,
                                  Scalar* weights_out) {
  RayComposite<Scalar> out;
  Scalar transmittance = 1;
  const Scalar s = static_cast<Scalar>(neus.s), a = static_cast<Scalar>(neus.anneal);
  for (int k = 0; k < samples.count; ++k) {
    const Vec3<Scalar> g = Gradient(samples, k);
    const Vec3<Scalar> n = g / std::max(g.norm(), kMinGradientNorm<Scalar>);
    const Scalar alpha = NeusAlpha(samples.sdf[k], direction.dot(n), samples.step[k], s, a).alpha;
    const Scalar w = alpha * transmittance;
    if (weights_out) weights_out[k] = w;
    out.depth += w * samples.t[k];
    out.opacity += w;
    out.normal_sum += w * n;
    transmittance *= 1 - alpha;
  }
  return out;
}

template <typename Scalar>
void CompositeRayBackward(const RaySamplesView<Scalar>& samples, const Vec3<Scalar>& direction,
                          const NeusSettings& neus, Scalar dL_ddepth,
                          const Vec3<Scalar>& dL_dnormal, Scalar dL_dopacity, Scalar* d_sdf,
                          Scalar* d_gradient, double* d_s) {
  const int K = samples.count;
  const Scalar s = static_cast<Scalar>(neus.s), a = static_cast<Scalar>(neus.anneal);
  struct Forward {
    Vec3<Scalar> n;
    Scalar g_norm;
    NeusAlphaResult<Scalar> alpha;
    Scalar transmittance;
  };
  thread_local std::vector<Forward> fw;
  fw.resize(K);
  Scalar transmittance = 1;
  Vec3<Scalar> normal_sum = Vec3<Scalar>::Zero();
  for (int k = 0; k < K; ++k) {
    const Vec3<Scalar> g = Gradient(samples, k);
    fw[k].g_norm = std::max(g.norm(), kMinGradientNorm<Scalar>);
    fw[k].n = g / fw[k].g_norm;
    fw[k].alpha = NeusAlpha(samples.sdf[k], direction.dot(fw[k].n), samples.step[k], s, a);
    fw[k].transmittance = transmittance;
    normal_sum += fw[k].alpha.alpha * transmittance * fw[k].n;
    transmittance *= 1 - fw[k].alpha.alpha;
  }
  // n̂ = N/‖N‖  ⇒  ∂L/∂N = (I − n̂n̂ᵀ)·∂L/∂n̂ / ‖N‖.
  Vec3<Scalar> dL_dN = Vec3<Scalar>::Zero();
  const Scalar N_norm = normal_sum.norm();
  if (N_norm > 0) {
    const Vec3<Scalar> nhat = normal_sum / N_norm;
    dL_dN = (dL_dnormal - nhat * nhat.dot(dL_dnormal)) / N_norm;
  }
  // With g_k = ∂L/∂w_k and the downstream sum S_k = Σ_{j>k} g_j α_j ∏_{k<i<j}(1 − α_i):
  // ∂L/∂α_k = T_k·(g_k − S_k), and S_{k−1} = g_k α_k + (1 − α_k)·S_k. No division by 1 − α.
  Scalar downstream = 0;
  double ds = 0;
  for (int k = K - 1; k >= 0; --k) {
    const Forward& f = fw[k];
    const Scalar alpha = f.alpha.alpha;
    const Scalar g_w = dL_ddepth * samples.t[k] + dL_dopacity + dL_dN.dot(f.n);
    const Scalar dL_dalpha = f.transmittance * (g_w - downstream);
    downstream = g_w * alpha + (1 - alpha) * downstream;
    const Scalar w = alpha * f.transmittance;
    // n_k enters twice: in N (weight w_k) and in cos = r·n_k inside α_k.
    const Vec3<Scalar> dL_dn = w * dL_dN + dL_dalpha * f.alpha.d_cos * direction;
    const Vec3<Scalar> dL_dg = (dL_dn - f.n * f.n.dot(dL_dn)) / f.g_norm;
    d_sdf[k] = dL_dalpha * f.alpha.d_sdf;
    d_gradient[3 * k] = dL_dg.x();
    d_gradient[3 * k + 1] = dL_dg.y();
    d_gradient[3 * k + 2] = dL_dg.z();
    ds += static_cast<double>(dL_dalpha * f.alpha.d_s);
  }
  *d_s += ds;
}

#define SEMFIELD_INSTANTIATE(Scalar)                                                             \
  template struct RayComposite<Scalar>;                                                          \
  template RayComposite<Scalar> CompositeRay(const RaySamplesView<Scalar>&, const Vec3<Scalar>&, \
                                             const NeusSettings&, Scalar*);                      \
  template void CompositeRayBackward(const RaySamplesView<Scalar>&, const Vec3<Scalar>&,         \
                                     const NeusSettings&, Scalar, const Vec3<Scalar>&, Scalar,   \
                                     Scalar*, Scalar*, double*);
SEMFIELD_INSTANTIATE(float)
SEMFIELD_INSTANTIATE(double)
#undef SEMFIELD_INSTANTIATE

}  // namespace semfield
