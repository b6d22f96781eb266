#pragma once
// Dense depth per view by plane-sweep stereo (for the coarse geometry): for each hypothesis
// of constant z-depth in the reference view, every neighbour image is warped onto it by the
// plane's homography (exact for orthographic and pinhole cameras alike: a plane maps to a
// plane), and compared by zero-mean normalised cross-correlation (ZNCC) over a window;
// the neighbours' scores are pooled leaving out the worst (an occlusion), the best plane is
// refined to sub-step depth by a parabola through its neighbours' scores, and then each
// view's depth is checked against its neighbours' (geometric consistency). Depth without a
// distinct peak, a good score, or agreeing neighbours is NaN.
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/image.h"
#include "semfield/io/dataset.h"

namespace semfield {

struct StereoOptions {
  int neighbours = 5;                   // views compared with each reference (4–6)
  double max_neighbour_angle_deg = 15;  // between viewing directions
  int window = 7;                       // ZNCC window, pixels (odd)
  double plane_step_px = 1.0;           // plane spacing: this much parallax in the widest pair
  int max_planes = 400;
  double min_score = 0.4;        // pooled ZNCC of the best plane
  double min_peak_ratio = 1.05;  // (1 − second best) / (1 − best), second best ≥ 3 planes off
  int min_consistent = 2;        // neighbours whose depth agrees (fewer if fewer compared)
  double consistency_steps = 2.0;  // agreement within this many plane steps
  // Work on images reduced by this factor (1, 2, 4): the planes needed scale with the
  // resolution too, so half resolution is an eighth of the work; coarse depth needs no more (the
  // photogrammetry the reference uses computes its depth maps at half resolution by default).
  // 0: automatic, the largest factor that leaves the images at least kAutomaticWidth wide
  // (2 for 1024-wide images, 1 below): smaller images lose the texture stereo matches.
  int downsample = 0;
  static constexpr int kAutomaticWidth = 512;
  int DownsampleFor(int width) const;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

// The depth range to sweep in one view: z-depths of sparse scene points (triangulated
// features) seen in it.
struct DepthRange {
  double near = 0, far = 0;
};

struct StereoDepth {
  FloatImage depth;       // z-depth, NaN where unreliable
  FloatImage confidence;  // 0..1: score × peak distinctness × agreeing fraction
  std::vector<int> neighbours;
  int planes = 0;
  double plane_step = 0;  // z-depth units
};

// The neighbours of view `reference`: `count` views within `max_angle_deg` of its viewing
// direction, those nearest to two thirds of that angle first (precision against overlap),
// excluding views of (nearly) the same direction. A view with none that close (a stereo pair
// taken further apart) gets the nearest one within twice the angle.
std::vector<int> StereoNeighbours(const Dataset& dataset, int reference, int count,
                                  double max_angle_deg);

// The z-depth range of view `v` from scene points: their 2nd to 98th percentile of those in
// its image, widened by 10% (at least 8 pixel footprints); all points' range if fewer than
// 20 are in its image.
DepthRange SweepRange(const Camera& camera, const std::vector<Eigen::Vector3d>& points);

// Dense depth of every view (parallel over views), with geometric consistency across them.
// `ranges` per view. Views without images are left empty.
std::vector<StereoDepth> SweepDepth(const Dataset& dataset, const std::vector<DepthRange>& ranges,
                                    const StereoOptions& options);

}  // namespace semfield
