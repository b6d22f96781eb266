#pragma once
// A surface judged from one view, as a height map is: per pixel of the view, the surface its
// ray meets first against the truth's (the simulator's depth and normal maps of that view).
// What a single view's reconstruction (photometric stereo) recovers and claims is exactly
// this: the slopes and heights it sees.
#include <array>
#include <cstdint>

#include "semfield/core/camera.h"
#include "semfield/core/image.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

struct ViewSurfaceMetrics {
  std::int64_t pixels = 0;       // compared: both surfaces seen, the truth within the range
  double max_incidence_deg = 0;  // the range: true normals this close to the view axis
  // Angle between the surface's normal and the truth's (degrees).
  double normal_error_median_deg = 0, normal_error_mean_deg = 0, normal_error_p90_deg = 0;
  // Height toward the camera, the offset between the two removed (their median difference):
  // the RMS of what is left, scene units.
  double height_rms = 0;
  // Relief: the 99th less the 1st percentile of the heights over the compared pixels,
  // scene units; estimate / truth.
  double relief_truth = 0, relief_estimate = 0, relief_ratio = 0;
};

// `true_depth`: z-depth, NaN where the pixel sees nothing; `true_normal`: world normals (x, y,
// z planes). Pixels where `mesh` is not hit or the truth is out of range do not count.
ViewSurfaceMetrics CompareInView(const TriangleMesh& mesh, const Camera& camera,
                                 const FloatImage& true_depth,
                                 const std::array<FloatImage, 3>& true_normal,
                                 double max_incidence_deg = 60);

}  // namespace semfield
