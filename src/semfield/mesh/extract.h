#pragma once
// Zero-level-set extraction (SPEC §8): a coarse pass over the whole box finds where the
// surface is; a fine marching-cubes pass at `resolution` samples per axis covers the
// bounding box of the coarse surface plus a margin, and evaluates the field only in blocks
// the surface can reach (the field is close to 1-Lipschitz), not at all 134 M grid points.
#include <cstdint>
#include <string_view>

#include "semfield/core/memory_budget.h"
#include "semfield/core/scene_box.h"
#include "semfield/core/sdf_function.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

struct ExtractionOptions {
  int resolution = 512;        // samples along the fine box's longest axis
  int coarse_resolution = 64;  // cells per axis of the coarse pass over the whole box
  double margin = 0.1;         // fine box = coarse surface bounds + this fraction per side
  // A fine block of 8³ voxels is evaluated when |f| at its centre is below this many block
  // half-diagonals (1 would suffice for an exact distance field; the slack covers a field
  // whose gradient norm exceeds 1 a little).
  double band = 2.0;

  void Check(std::string_view prefix = {}) const;
};

struct ExtractionStats {
  std::int64_t coarse_points = 0;
  std::int64_t block_points = 0;  // block centres evaluated
  std::int64_t fine_points = 0;   // voxels evaluated in active blocks
  std::int64_t dense_points = 0;  // what a dense fine grid would have evaluated
  double voxel_size = 0;          // of the fine grid, in the box's units
  SceneBox fine_box;
};

// The surface f = 0 inside `box` (coordinates of the box), triangles oriented with normals
// along ∇f (outwards for a field negative inside). Empty if f does not change sign. Open
// where the surface reaches the edge of the fine grid (no cap closes it there).
// The memory ExtractSurface and the mesh's later processing take: the dense block grid
// over the fine box at its largest (the whole box), and the surface's voxels and triangles
// for a surface of a few box faces' area (a wrinkled specimen has more). `prefix` is where
// the options' keys live ("extract.").
MemoryEstimate EstimateExtractionMemory(const ExtractionOptions& options, std::string_view prefix);

TriangleMesh ExtractSurface(const SdfFunction& sdf, const SceneBox& box,
                            const ExtractionOptions& options, ExtractionStats* stats = nullptr);

}  // namespace semfield
