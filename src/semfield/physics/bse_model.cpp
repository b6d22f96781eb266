#include "semfield/physics/bse_model.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "semfield/core/error.h"

namespace semfield {

BseParameters BseParameters::Initial(int segment_count) {
  if (segment_count < 1) ThrowSettingError("bse.segments", "need at least one segment");
  BseParameters params;
  params.c.assign(segment_count, 0.5);
  params.d.assign(segment_count, 0.0);
  params.e.assign(segment_count, 0.0);
  return params;
}

void BseParameters::Check() const {
  if (c.empty()) ThrowSettingError("bse", "no segments");
  if (d.size() != c.size() || e.size() != c.size())
    ThrowSettingError("bse", "c, d and e must have one entry per segment");
  auto finite = [](const auto& values) {
    for (double v : values)
      if (!std::isfinite(v)) return false;
    return true;
  };
  if (!finite(c) || !finite(d) || !finite(e) || !finite(p))
    ThrowSettingError("bse", "parameters must be finite");
}

bool BseAngles::Valid() const { return theta < kBseMaxIncidence; }

Eigen::Vector3d BseCameraNormal(const Eigen::Vector3d& n_world, const Eigen::Matrix3d& R_w2c) {
  Eigen::Vector3d m = R_w2c * n_world;
  m.y() = -m.y();
  m.z() = -m.z();
  return m.normalized();
}

BseAngles ComputeBseAngles(const Eigen::Vector3d& n_world, const Eigen::Matrix3d& R_w2c) {
  const Eigen::Vector3d m = BseCameraNormal(n_world, R_w2c);
  return {std::acos(std::clamp(m.z(), -1.0, 1.0)), std::atan2(m.y(), m.x())};
}

BseForwardModel::BseForwardModel(std::vector<double> segment_azimuths_deg) {
  if (segment_azimuths_deg.empty())
    ThrowSettingError("segment_azimuths_deg", "need at least one segment");
  for (double a : segment_azimuths_deg) {
    if (!std::isfinite(a)) ThrowSettingError("segment_azimuths_deg", "must be finite");
    const double rad = a * std::numbers::pi / 180.0;
    azimuth_rad_.push_back(rad);
    cos_azimuth_.push_back(std::cos(rad));
    sin_azimuth_.push_back(std::sin(rad));
  }
}

namespace {

void CheckSegment(const BseParameters& params, int segment, int segment_count) {
  if (params.SegmentCount() != segment_count)
    throw std::logic_error("BSE parameters have " + std::to_string(params.SegmentCount()) +
                           " segments, the model " + std::to_string(segment_count));
  if (segment < 0 || segment >= segment_count) throw std::logic_error("segment index out of range");
}

double Polynomial(const std::array<double, 4>& p, double theta) {
  return 1.0 + theta * (p[0] + theta * (p[1] + theta * (p[2] + theta * p[3])));
}

double PolynomialDerivative(const std::array<double, 4>& p, double theta) {
  return p[0] + theta * (2.0 * p[1] + theta * (3.0 * p[2] + theta * 4.0 * p[3]));
}

}  // namespace

double BseForwardModel::Evaluate(const BseParameters& params, int segment, double theta,
                                 double phi) const {
  CheckSegment(params, segment, SegmentCount());
  const double g = Polynomial(params.p, theta);
  return params.d[segment] * g * std::sin(theta) * std::cos(phi - azimuth_rad_[segment]) +
         params.e[segment] * g * std::cos(theta) + params.c[segment];
}

double BseForwardModel::Evaluate(const BseParameters& params, int segment,
                                 const Eigen::Vector3d& n_world, const Eigen::Matrix3d& R_w2c,
                                 Eigen::Vector3d* dF_dn, BseParameterGradient* dF_dparams) const {
  CheckSegment(params, segment, SegmentCount());
  const Eigen::Vector3d m = BseCameraNormal(n_world, R_w2c);
  const double theta = std::acos(std::clamp(m.z(), -1.0, 1.0));
  const double g = Polynomial(params.p, theta);
  const double in_plane = InPlane(m, segment);
  const double d = params.d[segment], e = params.e[segment];
  const double shape = d * in_plane + e * m.z();
  if (dF_dparams) {
    dF_dparams->c = 1.0;
    dF_dparams->d = g * in_plane;
    dF_dparams->e = g * m.z();
    double power = theta;
    for (int k = 0; k < 4; ++k, power *= theta) dF_dparams->p[k] = power * shape;
  }
  if (dF_dn) {
    // Gradient in m, with θ = arccos(m_z) seen as a function of m_z alone; projecting onto
    // the tangent plane below makes the choice of extension off the sphere irrelevant.
    Eigen::Vector3d dF_dm(g * d * cos_azimuth_[segment], g * d * sin_azimuth_[segment], g * e);
    const double sin_theta = std::hypot(m.x(), m.y());
    if (sin_theta > 1e-12) dF_dm.z() -= PolynomialDerivative(params.p, theta) * shape / sin_theta;
    // m = D·R·n / ‖n‖ with D = diag(1, −1, −1) and ‖D·R·n‖ = ‖n‖.
    Eigen::Vector3d dF_dv = (dF_dm - m * m.dot(dF_dm)) / n_world.norm();
    dF_dv.y() = -dF_dv.y();
    dF_dv.z() = -dF_dv.z();
    *dF_dn = R_w2c.transpose() * dF_dv;
  }
  return g * shape + params.c[segment];
}

bool BseForwardModel::EvaluateSegments(const BseParameters& params, const Eigen::Vector3d& n_world,
                                       const Eigen::Matrix3d& R_w2c, std::span<double> F) const {
  if (static_cast<int>(F.size()) != SegmentCount())
    throw std::logic_error("BseForwardModel::EvaluateSegments: one value per segment");
  CheckSegment(params, 0, SegmentCount());
  const Eigen::Vector3d m = BseCameraNormal(n_world, R_w2c);
  const double theta = std::acos(std::clamp(m.z(), -1.0, 1.0));
  const double g = Polynomial(params.p, theta);
  for (int segment = 0; segment < SegmentCount(); ++segment) {
    const double shape = params.d[segment] * InPlane(m, segment) + params.e[segment] * m.z();
    F[segment] = g * shape + params.c[segment];
  }
  return BseAngles{theta, 0}.Valid();
}

}  // namespace semfield
