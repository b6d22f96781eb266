#pragma once
// Height profiles across a specimen, read from a mesh as a stylus or an AFM line scan reads
// them, and the steps along a profile with their heights: how the paper reads 478 nm print
// layers, 782 nm pollen texture and 1.559 µm fracture steps from its reconstructions.
//
// Heights are the topmost surface along the stage normal (+z), since the specimen sits on
// the substrate z = 0 of the scene frame. A step is read between two treads, the flattest
// points of the profile on either side of a riser: its level height is their difference in
// z (a print's layer height, what the stage normal measures), its height across the treads
// that difference less the treads' mean slope times their distance (a step on an inclined
// facet: ISO 5436-1's separation of parallel lines through the two sides).
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/triangle_mesh.h"

namespace semfield {

struct HeightProfile {
  Eigen::Vector2d from = Eigen::Vector2d::Zero(), to = Eigen::Vector2d::Zero();  // x, y
  std::vector<double> s;  // distance from `from` along the line
  std::vector<double> z;  // height of the topmost surface there; NaN where there is none

  double Length() const { return (to - from).norm(); }
};

// `samples` (≥ 2) evenly spaced points from `from` to `to`, both included. Lengths are the
// mesh's units. InputError naming `what` for an empty mesh, a line of no length or
// non-finite ends.
HeightProfile SampleHeightProfile(const TriangleMesh& mesh, const Eigen::Vector2d& from,
                                  const Eigen::Vector2d& to, int samples,
                                  const std::string& what = "mesh");

struct StepOptions {
  double smoothing = 0.3;    // length over which the slope is fitted (suppresses texture)
  double contrast = 2.0;     // a riser is this many times steeper than the treads beside it
  double min_height = 0.05;  // |level height| below this is no step (the treads merge)

  void Check(std::string_view prefix = "") const;  // SettingError naming the option
};

struct Step {
  double s = 0;              // the riser: the steepest point between the treads
  double from = 0, to = 0;   // the treads' positions along the profile
  double level_height = 0;   // z at `to` minus z at `from` (rising along the profile: > 0)
  double height_across = 0;  // level_height less the treads' mean slope × (to − from)
};

// Steps along the profile, in order of s. Treads are the local minima of |slope| (a line
// fitted over `smoothing`); neighbouring treads without a riser steeper than `contrast` ×
// the steeper of them are one tread (the flatter point stands for it). A gap in the profile
// (no surface) separates treads: no step is read across it.
std::vector<Step> FindSteps(const HeightProfile& profile, const StepOptions& options = {});

}  // namespace semfield
