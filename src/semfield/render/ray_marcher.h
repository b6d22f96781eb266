#pragma once
// Stratified marching of rays through the scene box with empty-space skipping (SPEC §5).
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "semfield/core/camera.h"
#include "semfield/core/scene_box.h"
#include "semfield/render/occupancy_grid.h"

namespace semfield {

struct MarchOptions {
  // Δ, training units: the reference's 1024 steps across the diagonal of [−14, 14]³.
  double step = 0.0474;
  bool stratified = true;  // one random offset in [0, Δ) per ray (training); else Δ/2

  void Check(std::string_view prefix = {}) const;
};

// Samples of many rays, ray r owning samples [ray_begin[r], ray_begin[r + 1]).
struct RaySampleBatch {
  std::vector<std::int64_t> ray_begin;
  std::vector<float> t;         // distance of the sample (interval midpoint) along the ray
  std::vector<float> step;      // interval length
  std::vector<float> position;  // xyz per sample, training coordinates

  std::size_t RayCount() const { return ray_begin.empty() ? 0 : ray_begin.size() - 1; }
  std::size_t SampleCount() const { return t.size(); }
  void KeepFirstRays(std::size_t n);  // drops the rays from n on with their samples
};

// Rays in training coordinates. Deterministic for a seed, whatever the thread count: each
// ray draws its offset from its own counter-based stream. With `windows` (one per ray),
// ray r keeps only the intervals that overlap [windows[r].x(), windows[r].y()] — the same
// intervals, at the same places, as without a window; an empty window gives no samples.
// With a grid, intervals whose midpoint lies in an empty cell are skipped and a ray ends at
// the first midpoint in a cell marked inside the solid.
void MarchRays(std::span<const Ray> rays, const SceneBox& box, const OccupancyGrid* grid,
               const MarchOptions& options, std::uint64_t seed, RaySampleBatch& out,
               std::span<const Eigen::Vector2f> windows = {});

}  // namespace semfield
