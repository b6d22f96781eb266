#pragma once
// Stage tilts from the images, for a tilt series whose files do not record them (exports
// without metadata, a JEOL series without its log): the autocalibration of orthographic views.
//
// A single-axis stage tilts about the image x axis, so a point's image x is the same in every
// view (up to the drift) and its image y is the projection of its (y, z) onto the direction of
// the view's tilt: v_k = cos φ_k·Y + sin φ_k·Z + c_k, in pixels. The measurement matrix of the
// tracks seen in a few consecutive views therefore has rank 2 (Tomasi & Kanade 1992, in one
// image coordinate). To first order in the angles its rows lie on a line, at positions that
// are an affine image of the angles: windows of consecutive views give the ratios of the steps
// between them, even where the angles are not fixed (two orthographic views leave their angle
// free, the bas-relief ambiguity; three fix it, through the second order: Ullman's theorem).
// The one scale left, the series' range, is searched for the structure that fits the tracks
// best (robust least squares, the points eliminated); a bundle adjustment over every track
// and view (Ceres, Cauchy loss) then refines angles, offsets and points together.
//
// What images cannot tell: the tilts' zero (a rotation of the whole scene about the tilt
// axis) and their sign (the reflection: tilts negated, relief inverted). The estimate's gauge:
// its tilts have mean zero and increase with the views' index (the file order); import
// replaces both with the tilts that files do record, where some do.
#include <string_view>
#include <vector>

#include "semfield/coarse/features.h"
#include "semfield/io/dataset.h"

namespace semfield {

struct TiltEstimationOptions {
  FeatureOptions features;
  int neighbours = 2;  // each view matched with the next this many views
  int window = 9;      // views per factorisation window (fewer where tracks are too few; ≥ 3)
  int min_window_tracks = 12;  // tracks seen in every view of a window
  // Scale of the Cauchy loss: wrong matches along the tilt's direction pass the epipolar
  // test (on a repetitive texture many do), and a redescending loss ignores them.
  double loss_px = 0.5;
  double outlier_px = 3.0;  // observations further off after a first adjustment are dropped
  int max_iterations = 200;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

struct TiltEstimate {
  std::vector<double> tilts_deg;  // per view: mean zero, increasing with the index
  int tracks = 0, observations = 0, outliers = 0;
  double rms_px = 0;  // image-y reprojection error after the adjustment
  // The tracks' image-x spread across views after the drifts (1.4826 × the median absolute
  // deviation): about the keypoints' noise when the tilt axis is the image x axis.
  double axis_spread_px = 0;
  bool converged = false;
};

// InputError for fewer than three views, pinhole views, views without images, views the
// tracks do not link or whose tracks show no relief (naming the pair of views), a best range
// at the end of those searched, a view left with too few tracks, and an adjustment that
// leaves the windows' series.
TiltEstimate EstimateTilts(const Dataset& dataset, const TiltEstimationOptions& options);

}  // namespace semfield
