#pragma once
// Volume compositing of one ray's samples (SPEC §5) and its backward pass into the
// per-sample quantities the field engine consumes: dL/df and dL/d(∇ₓf).
//
//   w_k = α_k ∏_{j<k}(1 − α_j);  D̂ = Σ w_k t_k;  N = Σ w_k ∇f_k/‖∇f_k‖;  n̂ = N/‖N‖;  O = Σ w_k
#include <Eigen/Core>

namespace semfield {

struct NeusSettings {
  double s = 20.0;      // inverse standard deviation of the logistic density, 1/training unit
  double anneal = 0.0;  // cos-anneal ratio a = min(1, step / 20000)
};

// One ray's samples: arrays of `count` entries (gradient: 3 per sample, xyz).
template <typename Scalar>
struct RaySamplesView {
  const Scalar* sdf;
  const Scalar* gradient;
  const Scalar* t;     // distance of the sample along the ray (training units)
  const Scalar* step;  // length of the interval the sample stands for
  int count;
};

template <typename Scalar>
struct RayComposite {
  Scalar depth = 0;                                                              // D̂
  Scalar opacity = 0;                                                            // O
  Eigen::Matrix<Scalar, 3, 1> normal_sum = Eigen::Matrix<Scalar, 3, 1>::Zero();  // N
  Eigen::Matrix<Scalar, 3, 1> Normal() const;  // n̂ (zero if N = 0)
};

template <typename Scalar>
RayComposite<Scalar> CompositeRay(const RaySamplesView<Scalar>& samples,
                                  const Eigen::Matrix<Scalar, 3, 1>& direction,
                                  const NeusSettings& neus, Scalar* weights_out = nullptr);

// Gradients of a loss L(D̂, n̂, O) with respect to the ray's samples. Writes (overwrites)
// d_sdf[k] and d_gradient[3k..3k+2]; adds ∂L/∂s to *d_s. Recomputes the forward pass (cheap
// next to the field) instead of storing it.
template <typename Scalar>
void CompositeRayBackward(const RaySamplesView<Scalar>& samples,
                          const Eigen::Matrix<Scalar, 3, 1>& direction, const NeusSettings& neus,
                          Scalar dL_ddepth, const Eigen::Matrix<Scalar, 3, 1>& dL_dnormal,
                          Scalar dL_dopacity, Scalar* d_sdf, Scalar* d_gradient, double* d_s);

}  // namespace semfield
