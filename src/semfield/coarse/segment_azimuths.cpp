#include "semfield/coarse/segment_azimuths.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "semfield/core/error.h"
#include "semfield/core/statistics.h"

namespace semfield {
namespace {

constexpr double kDeg = 180 / std::numbers::pi;
constexpr double kMaxIncidenceDeg = 60;  // SPEC §6: the model holds below

double Wrap(double deg) {  // to (−180, 180]
  deg = std::fmod(deg, 360.0);
  if (deg <= -180) deg += 360;
  if (deg > 180) deg -= 360;
  return deg;
}

}  // namespace

std::vector<double> AzimuthEstimate::FreeAzimuthsDeg() const {
  std::vector<double> out;
  for (const SegmentFit& s : segments) out.push_back(s.azimuth_deg);
  return out;
}

std::vector<double> AzimuthEstimate::AzimuthsDeg() const {
  std::vector<double> out;
  const int K = static_cast<int>(segments.size());
  for (int i = 0; i < K; ++i)
    out.push_back(Wrap(layout_offset_deg + layout_handedness * i * 360.0 / K));
  return out;
}

std::vector<double> AzimuthEstimate::SigmasDeg() const {
  std::vector<double> out;
  for (const SegmentFit& s : segments) out.push_back(std::max(layout_sigma_deg, s.sigma_deg));
  return out;
}

DetectorGuess AzimuthEstimate::Guess() const {
  DetectorGuess guess;
  const std::vector<double> azimuths = AzimuthsDeg();
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const SegmentFit& s = segments[i];
    guess.c.push_back(s.c);
    guess.d.push_back(s.d * std::cos((s.azimuth_deg - azimuths[i]) / kDeg));
    guess.e.push_back(s.e);
  }
  return guess;
}

AzimuthSamples CollectAzimuthSamples(const Dataset& dataset,
                                     const std::vector<std::vector<Eigen::Vector3f>>& normals) {
  AzimuthSamples out;
  out.values.resize(dataset.SegmentCount());
  const double max_incidence = std::cos(kMaxIncidenceDeg / kDeg);
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (std::size_t v = 0; v < dataset.views.size(); ++v) {
    const View& view = dataset.views[v];
    if (!view.HasBse() || normals[v].empty()) continue;
    const Eigen::Matrix3d to_detector = flip * view.camera.R();
    const int width = view.camera.width();
    for (int r = 0; r < view.camera.height(); ++r)
      for (int c = 0; c < width; ++c) {
        const Eigen::Vector3f& n = normals[v][static_cast<std::size_t>(r) * width + c];
        if (!n.allFinite()) continue;
        const Eigen::Vector3d m = (to_detector * n.cast<double>()).normalized();
        if (m.z() < max_incidence) continue;
        out.normals.push_back(m);
        for (std::size_t q = 0; q < view.segments.size(); ++q)
          out.values[q].push_back(view.segments[q](r, c) / 255.0f);
      }
  }
  return out;
}

AzimuthEstimate FitSegmentAzimuths(const AzimuthSamples& samples) {
  const int n = static_cast<int>(samples.normals.size());
  if (n < 100)
    throw InputError(fmt::format(
        "segment azimuths: {} usable pixels (confident coarse normals below 60° incidence); at "
        "least 100 are needed: give the segment azimuths (segment_azimuths_deg in scene.yaml)",
        n));
  AzimuthEstimate out;
  Eigen::MatrixXd A(n, 4);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& m = samples.normals[i];
    A.row(i) << 1, m.x(), m.y(), m.z();
  }
  // Every direction of the normal counts alike, however many facets of the specimen face it:
  // the linear model is an approximation, and an uneven spread of normals would turn its
  // error into a bias of the azimuths towards the directions most facets face.
  constexpr int kAzimuthBins = 16, kIncidenceBins = 4;
  std::vector<int> bin(n), count(kAzimuthBins * kIncidenceBins, 0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& m = samples.normals[i];
    const double azimuth = std::atan2(m.y(), m.x()) / (2 * std::numbers::pi) + 0.5;
    const double incidence = std::acos(std::clamp(m.z(), -1.0, 1.0)) / (kMaxIncidenceDeg / kDeg);
    bin[i] = std::min(static_cast<int>(azimuth * kAzimuthBins), kAzimuthBins - 1) * kIncidenceBins +
             std::min(static_cast<int>(incidence * kIncidenceBins), kIncidenceBins - 1);
    ++count[bin[i]];
  }
  int occupied = 0;
  for (int c : count) occupied += c > 0;
  Eigen::VectorXd balance(n);
  for (int i = 0; i < n; ++i) balance[i] = static_cast<double>(n) / (occupied * count[bin[i]]);
  for (std::size_t q = 0; q < samples.values.size(); ++q) {
    Eigen::VectorXd y(n);
    for (int i = 0; i < n; ++i) y[i] = samples.values[q][i];
    Eigen::VectorXd w = balance, x = Eigen::Vector4d::Zero();
    double sigma = 1;
    Eigen::VectorXd residual(n);
    for (int iteration = 0; iteration < 20; ++iteration) {
      const Eigen::MatrixXd Aw = A.array().colwise() * w.array();
      const Eigen::Vector4d next = (Aw.transpose() * A).ldlt().solve(Aw.transpose() * y);
      residual = y - A * next;
      std::vector<double> abs(n);
      for (int i = 0; i < n; ++i) abs[i] = std::abs(residual[i]);
      sigma = std::max(1.4826 * Median(abs), 1e-4);
      const double k = 1.345 * sigma;
      for (int i = 0; i < n; ++i) w[i] = balance[i] * (abs[i] <= k ? 1.0 : k / abs[i]);
      const bool converged = (next - x).norm() < 1e-7;
      x = next;
      if (converged) break;
    }
    SegmentFit fit;
    fit.c = x[0];
    fit.e = x[3];
    fit.d = std::hypot(x[1], x[2]);
    fit.samples = n;
    fit.azimuth_deg = Wrap(std::atan2(x[2], x[1]) * kDeg);
    double sum = 0;
    int inliers = 0;
    for (int i = 0; i < n; ++i)
      if (w[i] == balance[i]) {
        sum += residual[i] * residual[i];
        ++inliers;
      }
    fit.residual_rms = std::sqrt(sum / std::max(inliers, 1));
    // Standard error of φ: σ²(AᵀWA)⁻¹ for (a, b), through ∂φ/∂(a, b) = (−b, a)/(a² + b²).
    const Eigen::MatrixXd Aw = A.array().colwise() * w.array();
    const Eigen::Matrix4d covariance = sigma * sigma * (Aw.transpose() * A).inverse();
    const Eigen::Vector2d J = Eigen::Vector2d(-x[2], x[1]) / std::max(fit.d * fit.d, 1e-12);
    fit.sigma_deg = std::sqrt(std::max(0.0, J.dot(covariance.block<2, 2>(1, 1) * J))) * kDeg;
    if (fit.d < 1e-3)
      throw InputError(fmt::format(
          "segment azimuths: segment Q{} does not depend on the surface's tilt (fitted contrast "
          "{:.2g}): is it connected? Give the segment azimuths (segment_azimuths_deg in "
          "scene.yaml)",
          q + 1, fit.d));
    out.segments.push_back(fit);
  }
  // The nearest constrained layout, for each handedness.
  const int K = static_cast<int>(out.segments.size());
  double best_rms = 1e9;
  for (const int handedness : {1, -1}) {
    double sx = 0, sy = 0;
    for (int i = 0; i < K; ++i) {
      const double offset = (out.segments[i].azimuth_deg - handedness * i * 360.0 / K) / kDeg;
      sx += out.segments[i].d * std::cos(offset);
      sy += out.segments[i].d * std::sin(offset);
    }
    const double offset_deg = Wrap(std::atan2(sy, sx) * kDeg);
    double rms = 0, worst = 0;
    for (int i = 0; i < K; ++i) {
      const double deviation =
          std::abs(Wrap(out.segments[i].azimuth_deg - offset_deg - handedness * i * 360.0 / K));
      rms += deviation * deviation;
      worst = std::max(worst, deviation);
    }
    if (rms < best_rms) {
      best_rms = rms;
      out.layout_offset_deg = offset_deg;
      out.layout_handedness = handedness;
      out.layout_max_deviation_deg = worst;
      out.layout_sigma_deg = std::sqrt(rms / K) / std::sqrt(static_cast<double>(K));
    }
  }
  return out;
}

}  // namespace semfield
