#pragma once
// Geometry of the annular BSE detector under the pole piece (SPEC §9) and the ground-truth
// parameters Φ̄ it implies.
//
// The specimen is micrometres across and the detector millimetres away, so a segment is a
// fixed cone of directions in the camera frame: the annular sector of polar angles
// [a₁, a₂] from the beam axis and azimuths φ_i ± w/2. Directions are in the camera frame of
// SPEC §6 (x right, y up in the image, z toward the detector), where a surface whose normal
// leans toward azimuth φ_i faces segment i.
#include <array>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "semfield/physics/bse_model.h"

namespace semfield {

struct DetectorGeometry {
  // Segment centres, degrees counter-clockwise from image x with image y up (SPEC §1).
  std::vector<double> segment_azimuths_deg{-65.0, 205.0, 115.0, 25.0};
  double inner_radius_mm = 2.0;      // inner radius of the annulus
  double outer_radius_mm = 8.0;      // outer radius of the annulus
  double below_pole_piece_mm = 1.5;  // detector plane below the pole piece
  double working_distance_mm = 8.5;  // pole piece to specimen
  double gap_deg = 3.0;              // dead azimuth between neighbouring segments

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting

  int SegmentCount() const { return static_cast<int>(segment_azimuths_deg.size()); }
  double PolarMinRad() const;  // a₁ = atan(inner / (WD − below)) ≈ 15.9°
  double PolarMaxRad() const;  // a₂ = atan(outer / (WD − below)) ≈ 48.8°
  // w: the smallest spacing between neighbouring segment centres less the gap (87° for the
  // 4Q default, 117° for 3Q).
  double AzimuthWidthRad() const;
  double SolidAngle() const;  // of one segment, steradians: w·(cos a₁ − cos a₂)

  // Unit direction toward segment `segment` (§6 camera frame) for (u, v) ∈ [0, 1)²; uniform
  // (u, v) gives directions uniform in solid angle (u: cos of the polar angle, v: azimuth).
  Eigen::Vector3d SegmentDirection(int segment, double u, double v) const;
};

// The Lambertian integral of SPEC §9 over one segment, ∫ max(n·ω, 0) dω written in the form
// of §6 with g ≡ 1: D·sin θ·cos(φ − φ_i) + E·cos θ (valid while the whole segment is above
// the local horizon). Identical for all segments.
struct LambertianResponse {
  double D = 0;  // (sr) 2 sin(w/2)·[a/2 − sin 2a/4] from a₁ to a₂
  double E = 0;  // (sr) (w/2)(sin² a₂ − sin² a₁)
};
LambertianResponse SegmentLambertianResponse(const DetectorGeometry& detector);

// How the simulator turns the Lambertian response into Φ̄ (SPEC §9): d_i = s·gain_i·D,
// e_i = s·gain_i·E with s chosen so the brightest pixel (a normal facing the segment) is
// `brightest` for gain 1 and g ≡ 1; c_i the dark offsets. Gains and offsets are cycled
// when there are more segments than entries; they differ slightly as real segments do.
struct SimulatedBseOptions {
  double brightest = 0.8;                                    // intensity, 0..1
  std::vector<double> dark_offsets{0.10, 0.11, 0.09, 0.10};  // c_i, intensity
  std::vector<double> gains{1.00, 0.95, 1.05, 0.97};         // relative segment gains
  // Small tilt dependence of the backscatter yield, θ in radians.
  std::array<double, 4> p{0.04, -0.06, 0.02, 0.0};

  void Check(std::string_view prefix = {}) const;
};
BseParameters SimulatedBseParameters(const DetectorGeometry& detector,
                                     const SimulatedBseOptions& options);

}  // namespace semfield
