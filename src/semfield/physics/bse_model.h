#pragma once
// The self-calibrated BSE forward model of SPEC §6. The simulator renders with it (with the
// ground-truth parameters Φ̄) and the reconstruction learns Φ through it, so both use this
// one implementation, including its analytic derivatives.
//
// For a world normal n and the view's world-to-camera rotation R:
//   m = normalize(diag(1, −1, −1)·R·n)        (x right, y up in the image, z toward the detector)
//   θ = arccos(m_z), φ = atan2(m_y, m_x)
//   g(θ) = 1 + p₁θ + p₂θ² + p₃θ³ + p₄θ⁴
//   F_i = d_i·g(θ)·sin θ·cos(φ − φ_i) + e_i·g(θ)·cos θ + c_i
#include <array>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace semfield {

// Φ: per segment c_i, d_i, e_i; shared p₁..p₄.
struct BseParameters {
  std::vector<double> c, d, e;          // one entry per segment
  std::array<double, 4> p{0, 0, 0, 0};  // p₁..p₄ (θ in radians)

  // SPEC §6 start: c = 0.5, d = e = p = 0.
  static BseParameters Initial(int segment_count);
  int SegmentCount() const { return static_cast<int>(c.size()); }
  void Check() const;  // InputError: sizes differ, no segment, or non-finite values
};

// Derivatives of one segment's F_i with respect to that segment's parameters and the shared
// polynomial; every other segment's parameters do not enter F_i.
struct BseParameterGradient {
  double c = 0, d = 0, e = 0;
  std::array<double, 4> p{0, 0, 0, 0};
};

// Incidence θ ∈ [0, π] and azimuth φ ∈ (−π, π] of a normal in the §6 camera frame.
struct BseAngles {
  double theta = 0;
  double phi = 0;
  bool Valid() const;  // θ < 60°, the range where the model holds
};

// The upper bound of θ (radians) for which the model is used (SPEC §6: 60°).
inline constexpr double kBseMaxIncidence = 1.0471975511965976;

// n in the §6 camera frame, normalised: diag(1, −1, −1)·R·n / ‖n‖.
Eigen::Vector3d BseCameraNormal(const Eigen::Vector3d& n_world, const Eigen::Matrix3d& R_w2c);
BseAngles ComputeBseAngles(const Eigen::Vector3d& n_world, const Eigen::Matrix3d& R_w2c);

// The model for K segments at fixed azimuths. Evaluation is per (normal, segment); the
// renderer calls it once per ray and segment.
class BseForwardModel {
 public:
  // Azimuths φ_i in degrees, counter-clockwise from image x with image y up (SPEC §1).
  explicit BseForwardModel(std::vector<double> segment_azimuths_deg);

  int SegmentCount() const { return static_cast<int>(cos_azimuth_.size()); }
  double AzimuthRad(int segment) const { return azimuth_rad_[segment]; }

  // F_i from the angles directly (the E_BSE metric and the F_i(θ, φ_i) curves use this).
  double Evaluate(const BseParameters& params, int segment, double theta, double phi) const;

  // F_i for a world normal (any non-zero length: it is normalised). Optional outputs:
  // dF_dn, the gradient with respect to the given (unnormalised) world normal, which
  // includes the normalisation and is therefore orthogonal to n; dF_dparams.
  // At θ = 0 with p₁ ≠ 0 the model has a cone point (θ is not differentiable at the pole);
  // there the θ-term of dF_dn is taken as 0.
  double Evaluate(const BseParameters& params, int segment, const Eigen::Vector3d& n_world,
                  const Eigen::Matrix3d& R_w2c, Eigen::Vector3d* dF_dn = nullptr,
                  BseParameterGradient* dF_dparams = nullptr) const;
  // F_i of every segment for one world normal (F: SegmentCount() values), as Evaluate gives
  // them, with the normal's angles found once (the renderer's per-pixel maps). Returns
  // whether the normal lies where the model holds (BseAngles::Valid); F is filled either way.
  bool EvaluateSegments(const BseParameters& params, const Eigen::Vector3d& n_world,
                        const Eigen::Matrix3d& R_w2c, std::span<double> F) const;

 private:
  // sin θ·cos(φ − φ_i) of a unit camera-frame normal m: m_x cos φ_i + m_y sin φ_i (no atan2).
  double InPlane(const Eigen::Vector3d& m, int segment) const {
    return m.x() * cos_azimuth_[segment] + m.y() * sin_azimuth_[segment];
  }
  std::vector<double> azimuth_rad_, cos_azimuth_, sin_azimuth_;
};

}  // namespace semfield
