#pragma once
// The NeuS alpha of SPEC §5 and its closed-form derivatives, per sample.
//
//   c  = −(relu(−cos·0.5 + 0.5)·(1 − a) + relu(−cos)·a)   cos = r·n, a = cos-anneal ratio
//   f₋ = f − c·Δ/2,  f₊ = f + c·Δ/2
//   α  = clamp((σ(s·f₋) − σ(s·f₊) + 1e−5) / (σ(s·f₋) + 1e−5), 0, 1)
#include <algorithm>
#include <cmath>

namespace semfield {

template <typename Scalar>
struct NeusAlphaResult {
  Scalar alpha;
  // ∂α/∂f, ∂α/∂cos, ∂α/∂s; zero where the clamp is active.
  Scalar d_sdf, d_cos, d_s;
};

template <typename Scalar>
inline Scalar Logistic(Scalar x) {
  return Scalar(1) / (Scalar(1) + std::exp(-x));
}

template <typename Scalar>
NeusAlphaResult<Scalar> NeusAlpha(Scalar sdf, Scalar cos, Scalar step, Scalar s, Scalar anneal) {
  constexpr Scalar kEps = Scalar(1e-5);
  const bool soft_on = -cos * Scalar(0.5) + Scalar(0.5) > 0;
  const bool hard_on = -cos > 0;
  const Scalar c =
      -((soft_on ? -cos * Scalar(0.5) + Scalar(0.5) : Scalar(0)) * (Scalar(1) - anneal) +
        (hard_on ? -cos : Scalar(0)) * anneal);
  const Scalar dc_dcos =
      (soft_on ? Scalar(0.5) * (Scalar(1) - anneal) : Scalar(0)) + (hard_on ? anneal : Scalar(0));
  const Scalar f_prev = sdf - c * step * Scalar(0.5);
  const Scalar f_next = sdf + c * step * Scalar(0.5);
  const Scalar A = Logistic(s * f_prev);
  const Scalar B = Logistic(s * f_next);
  const Scalar raw = (A - B + kEps) / (A + kEps);
  NeusAlphaResult<Scalar> r{std::clamp(raw, Scalar(0), Scalar(1)), 0, 0, 0};
  if (raw <= Scalar(0) || raw >= Scalar(1)) return r;
  const Scalar dalpha_dA = B / ((A + kEps) * (A + kEps));
  const Scalar dalpha_dB = Scalar(-1) / (A + kEps);
  const Scalar dA = A * (Scalar(1) - A);  // σ' at s·f₋
  const Scalar dB = B * (Scalar(1) - B);
  const Scalar d_fprev = dalpha_dA * dA * s;  // ∂α/∂f₋
  const Scalar d_fnext = dalpha_dB * dB * s;  // ∂α/∂f₊
  r.d_sdf = d_fprev + d_fnext;
  r.d_cos = (d_fnext - d_fprev) * step * Scalar(0.5) * dc_dcos;
  r.d_s = dalpha_dA * dA * f_prev + dalpha_dB * dB * f_next;
  return r;
}

}  // namespace semfield
