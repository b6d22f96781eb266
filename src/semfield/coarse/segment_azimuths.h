#pragma once
// The BSE segments' azimuths from coarse normals (part of the coarse geometry): no vendor records
// them. Away from shadows and at moderate incidence, the SPEC §6 model with g ≈ 1 is linear in
// the normal m in the detector frame (x right, y up, z towards the detector):
//   I_i ≈ c_i + a_i·m_x + b_i·m_y + e_i·m_z,   a_i = d_i·cos φ_i,  b_i = d_i·sin φ_i,
// fitted per segment by iteratively reweighted least squares (Huber weights: shadows and
// wrong normals are outliers); φ_i = atan2(b_i, a_i), d_i = hypot(a_i, b_i). Also the layout
// the detector is built as: one offset, segments 360°/K apart, either handedness.
#include <vector>

#include <Eigen/Core>

#include "semfield/io/dataset.h"

namespace semfield {

// Samples of the fit: normals in the detector frame (SPEC §6 m) and each segment's image
// value (0..1) there.
struct AzimuthSamples {
  std::vector<Eigen::Vector3d> normals;
  std::vector<std::vector<float>> values;  // [segment][sample]
};

struct SegmentFit {
  double azimuth_deg = 0;      // φ_i, in (−180, 180]
  double sigma_deg = 0;        // its standard error
  double c = 0, d = 0, e = 0;  // the SPEC §6 parameters at g ≡ 1
  double residual_rms = 0;     // of the inliers (Huber weight 1)
  int samples = 0;
};

struct AzimuthEstimate {
  std::vector<SegmentFit> segments;
  // The constrained layout φ_i = offset + handedness·i·360°/K nearest to the free fit.
  double layout_offset_deg = 0;
  int layout_handedness = 1;            // +1: counter-clockwise Q1→Q2→…, −1: clockwise
  double layout_max_deviation_deg = 0;  // of the free fit from it
  double layout_sigma_deg = 0;          // standard error of the offset, from the deviations

  // The images determine the azimuths when the free fit is within a third of the segments'
  // spacing (30° for 4Q, 40° for 3Q) of a layout as detectors are built: each fitted angle
  // then lies nearest its own place in the layout, with a margin. The estimate is that
  // layout (stereo normals are flattened along the parallax, which bends the free fit's
  // angles, by up to 17° on 512-px images, but not their layout). A free fit further from
  // every layout means the fit failed (the surface's normals face too few ways, as a
  // woodpile's bars do) far more often than a detector built irregularly.
  double LayoutToleranceDeg() const { return 120.0 / static_cast<double>(segments.size()); }
  bool Determined() const { return layout_max_deviation_deg <= LayoutToleranceDeg(); }
  std::vector<double> AzimuthsDeg() const;  // the layout's
  std::vector<double> SigmasDeg() const;
  std::vector<double> FreeAzimuthsDeg() const;
  // SPEC §6 Φ at g ≡ 1 at the layout's azimuths: each segment's c and e, and the part of its
  // (a, b) along the azimuth as d.
  DetectorGuess Guess() const;
};

// The samples of a dataset given per-view world normal maps (row-major, NaN where unknown or
// not sampled): every pixel with a normal below 60° incidence.
AzimuthSamples CollectAzimuthSamples(const Dataset& dataset,
                                     const std::vector<std::vector<Eigen::Vector3f>>& normals);

// InputError if fewer than 100 samples or a segment shows no dependence on the normal.
AzimuthEstimate FitSegmentAzimuths(const AzimuthSamples& samples);

}  // namespace semfield
