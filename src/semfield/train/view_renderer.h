#pragma once
// Rendering the trained field along arbitrary rays (evaluation, per-view output maps): the
// same marching and compositing as training, without jitter.
#include <array>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "semfield/sim/ray_caster.h"
#include "semfield/train/trainer.h"

namespace semfield {

struct RenderedRay {
  float depth = 0;  // distance along the ray, training units
  float opacity = 0;
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit, world
};

// Rays in training coordinates, processed in batches to bound memory. With `surface` (the
// extracted zero level set, training coordinates), for the maps at full image size, each
// ray is composited from kSurfaceWindowSteps marching steps before where it first meets
// that surface (a ray that misses it gets opacity 0): first only to as many steps past it,
// which absorbs a ray of a trained, sharp field at a third of the whole ray's cost, and, for
// a ray left with more than kSurfaceWindowLeak transmittance, again to the end of the box.
// Only the empty space in front of the surface is skipped.
inline constexpr int kSurfaceWindowSteps = 6;
inline constexpr float kSurfaceWindowLeak = 1e-3f;
std::vector<RenderedRay> RenderRays(const Trainer& trainer, std::span<const Ray> rays,
                                    const RayCaster* surface = nullptr);

}  // namespace semfield

namespace semfield {

// SPEC §8 per-view outputs of a trained reconstruction, at every `stride`-th pixel.
struct ViewMaps {
  int index = 0;
  FloatImage z_depth;  // scene units, NaN where the ray found no surface
  FloatImage opacity;
  std::array<FloatImage, 3> normal;   // world normal x, y, z
  std::vector<FloatImage> predicted;  // F_i(n̂; Φ̂) per segment, NaN where θ ≥ 60°
  std::vector<FloatImage> shadow;     // ψ̂_i = |F_i(n̂; Φ̂) − b_i| (NaN without BSE images)
  std::vector<FloatImage> mask;  // 1 where the pair would enter L_BSE (θ < 60° and the shadow mask)
};

// `surface`: as for RenderRays.
ViewMaps RenderViewMaps(const Trainer& trainer, int view, int stride = 1,
                        const RayCaster* surface = nullptr);

// The triangles of `surface` (training coordinates) that a ray through every stride-th
// pixel of some view meets first (a triangle once per ray that meets it).
std::vector<int> TrianglesSeen(const TrainingScene& scene, const RayCaster& surface, int stride);

}  // namespace semfield
