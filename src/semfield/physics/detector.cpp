#include "semfield/physics/detector.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "semfield/core/error.h"

namespace semfield {

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

bool Positive(double v) { return std::isfinite(v) && v > 0; }

}  // namespace

void DetectorGeometry::Check(std::string_view prefix) const {
  if (segment_azimuths_deg.empty())
    ThrowSettingError(prefix, "segment_azimuths_deg", "need at least one segment");
  for (double a : segment_azimuths_deg)
    if (!std::isfinite(a)) ThrowSettingError(prefix, "segment_azimuths_deg", "must be finite");
  if (!Positive(inner_radius_mm)) ThrowSettingError(prefix, "inner_radius_mm", "must be > 0");
  if (!Positive(outer_radius_mm) || outer_radius_mm <= inner_radius_mm)
    ThrowSettingError(prefix, "outer_radius_mm", "must exceed the inner radius");
  if (!std::isfinite(below_pole_piece_mm) || below_pole_piece_mm < 0)
    ThrowSettingError(prefix, "below_pole_piece_mm", "must be >= 0");
  if (!Positive(working_distance_mm) || working_distance_mm <= below_pole_piece_mm)
    ThrowSettingError(prefix, "working_distance_mm",
                      "must exceed the detector's distance below the pole piece");
  if (!std::isfinite(gap_deg) || gap_deg < 0) ThrowSettingError(prefix, "gap_deg", "must be >= 0");
  if (!(AzimuthWidthRad() > 0))
    ThrowSettingError(prefix, "gap_deg",
                      "leaves no azimuth for the segments (segments too close or gap too wide)");
}

double DetectorGeometry::PolarMinRad() const {
  return std::atan(inner_radius_mm / (working_distance_mm - below_pole_piece_mm));
}

double DetectorGeometry::PolarMaxRad() const {
  return std::atan(outer_radius_mm / (working_distance_mm - below_pole_piece_mm));
}

double DetectorGeometry::AzimuthWidthRad() const {
  if (segment_azimuths_deg.size() < 2) return 2 * std::numbers::pi - gap_deg * kDegree;
  std::vector<double> sorted;
  for (double a : segment_azimuths_deg) sorted.push_back(std::remainder(a, 360.0));
  std::sort(sorted.begin(), sorted.end());
  double spacing = sorted.front() + 360.0 - sorted.back();
  for (size_t i = 1; i < sorted.size(); ++i) spacing = std::min(spacing, sorted[i] - sorted[i - 1]);
  return (spacing - gap_deg) * kDegree;
}

double DetectorGeometry::SolidAngle() const {
  return AzimuthWidthRad() * (std::cos(PolarMinRad()) - std::cos(PolarMaxRad()));
}

Eigen::Vector3d DetectorGeometry::SegmentDirection(int segment, double u, double v) const {
  const double cos_min = std::cos(PolarMinRad()), cos_max = std::cos(PolarMaxRad());
  const double cos_polar = cos_min - u * (cos_min - cos_max);
  const double sin_polar = std::sqrt(std::max(0.0, 1.0 - cos_polar * cos_polar));
  const double width = AzimuthWidthRad();
  const double azimuth = segment_azimuths_deg[segment] * kDegree + (v - 0.5) * width;
  return {sin_polar * std::cos(azimuth), sin_polar * std::sin(azimuth), cos_polar};
}

LambertianResponse SegmentLambertianResponse(const DetectorGeometry& detector) {
  const double a1 = detector.PolarMinRad(), a2 = detector.PolarMaxRad();
  const double w = detector.AzimuthWidthRad();
  auto sin2 = [](double a) { return std::sin(a) * std::sin(a); };
  auto primitive = [](double a) { return a / 2 - std::sin(2 * a) / 4; };  // ∫ sin² a da
  return {2 * std::sin(w / 2) * (primitive(a2) - primitive(a1)), (w / 2) * (sin2(a2) - sin2(a1))};
}

void SimulatedBseOptions::Check(std::string_view prefix) const {
  if (!Positive(brightest) || brightest > 1)
    ThrowSettingError(prefix, "brightest", "must lie in (0, 1]");
  if (dark_offsets.empty() || gains.empty())
    ThrowSettingError(prefix, "gains", "need at least one gain and one dark offset");
  for (double c : dark_offsets)
    if (!std::isfinite(c) || c < 0 || c >= brightest)
      ThrowSettingError(prefix, "dark_offsets", "must lie in [0, brightest)");
  for (double g : gains)
    if (!Positive(g)) ThrowSettingError(prefix, "gains", "must be positive");
  for (double v : p)
    if (!std::isfinite(v)) ThrowSettingError(prefix, "p", "must be finite");
}

BseParameters SimulatedBseParameters(const DetectorGeometry& detector,
                                     const SimulatedBseOptions& options) {
  detector.Check("detector.");
  options.Check("bse.");
  const LambertianResponse response = SegmentLambertianResponse(detector);
  const int segments = detector.SegmentCount();
  BseParameters params;
  params.p = options.p;
  for (int i = 0; i < segments; ++i) {
    const double c = options.dark_offsets[i % options.dark_offsets.size()];
    const double gain = options.gains[i % options.gains.size()];
    // max over θ of D sin θ + E cos θ is √(D² + E²).
    const double scale = (options.brightest - c) / std::hypot(response.D, response.E);
    params.c.push_back(c);
    params.d.push_back(scale * gain * response.D);
    params.e.push_back(scale * gain * response.E);
  }
  return params;
}

}  // namespace semfield
