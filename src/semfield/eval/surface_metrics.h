#pragma once
// Geometric metrics of SPEC §10: Chamfer distance, accuracy, completeness, F-score and the
// normal angular error between a reconstructed and a ground-truth surface, both sampled
// uniformly by area inside the same region of interest.
#include <cstdint>
#include <functional>
#include <optional>
#include <string_view>
#include <vector>

#include "semfield/core/camera.h"
#include "semfield/core/memory_budget.h"
#include "semfield/core/scene_box.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

struct SurfaceMetricOptions {
  int samples = 200000;           // points per surface, inside the region of interest
  double fscore_threshold = 0.5;  // distance for precision/recall, mesh units (µm for µm meshes)
  std::uint64_t seed = 0;
  // Region of interest; unset: RegionOfInterest(truth) below.
  std::optional<SceneBox> region;
  // Views of the truth: when given, a truth sample counts only where one of them sees it
  // (SeenByViews), so that surface no view reaches (the substrate under the specimen, faces
  // hidden in a cavity) is not counted as missing from the reconstruction. The truth mesh
  // must then be the whole surface, hidden parts included, since it also occludes.
  std::vector<Camera> truth_views;

  void Check(std::string_view prefix = {}) const;
};

// The specimen's bounding box above the substrate plane (the height of the truth mesh's
// largest upward-facing planar area, where simulated specimens stand), widened by 10 % of
// its size on each side (10 % of its height below the substrate): the substrate enters only
// around the specimen's foot, so that the open substrate does not dominate the scores.
SceneBox RegionOfInterest(const TriangleMesh& truth);

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;  // of the sampled triangle
};

// Area-uniform samples of the part of `mesh` inside `region` for which `keep` (if given;
// called from several threads) is true: rejection against the box and `keep`, drawing only
// from triangles whose bounds meet the box. Fewer than `count` (none, if no triangle meets
// the box) where too few candidates pass.
SurfaceSamples SampleSurface(const TriangleMesh& mesh, const SceneBox& region, int count,
                             std::uint64_t seed,
                             const std::function<bool(const Eigen::Vector3d&)>& keep = {});

struct SurfaceMetrics {
  double chamfer = 0;                            // (accuracy + completeness) / 2
  double accuracy = 0;                           // mean distance reconstruction → truth
  double completeness = 0;                       // mean distance truth → reconstruction
  double precision = 0, recall = 0, fscore = 0;  // at the threshold, in [0, 1]
  double normal_error_mean_deg = 0;              // truth sample → nearest reconstructed sample
  double normal_error_median_deg = 0;
  SceneBox region;
};

// The memory CompareSurfaces takes beyond the meshes: both surfaces' samples with their
// normals, search trees and distances (~420 bytes per sample and surface pair).
MemoryEstimate EstimateSurfaceMetricMemory(const SurfaceMetricOptions& options);

SurfaceMetrics CompareSurfaces(const TriangleMesh& reconstruction, const TriangleMesh& truth,
                               const SurfaceMetricOptions& options = {});

// A reconstruction split by what the views support (a flag per triangle; surface_support.h):
// the supported triangles compared with the truth as a mesh of their own (what
// extract.keep=supported writes), the others by their accuracy alone (their completeness
// says nothing). Areas are of the triangles whose centroid lies in the region of interest.
struct SupportSplit {
  std::optional<SurfaceMetrics> supported;     // none without a supported triangle in the region
  std::optional<double> unsupported_accuracy;  // none without an unsupported one
  double supported_area = 0, unsupported_area = 0;
};
SupportSplit CompareSupportedSurfaces(const TriangleMesh& reconstruction,
                                      const std::vector<std::uint8_t>& supported,
                                      const TriangleMesh& truth,
                                      const SurfaceMetricOptions& options = {});

}  // namespace semfield
