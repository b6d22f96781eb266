#pragma once
// One simulated view (SPEC §9): ground-truth depth and normals by ray casting, the
// shadow-free BSE F(n̄; Φ̄), soft shadows ψ̄, the noisy 8-bit segment images and the SE image.
#include <atomic>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "semfield/core/camera.h"
#include "semfield/core/image.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/physics/bse_model.h"
#include "semfield/physics/detector.h"
#include "semfield/physics/se_model.h"

namespace semfield {

inline constexpr int kMaxSegments = 16;

struct ViewRenderOptions {
  DetectorGeometry detector;
  BseParameters bse;                      // Φ̄
  int shadow_rays_per_segment = 64;       // Monte Carlo rays per segment and pixel
  double bse_noise_sigma = 0.9142 / 255;  // additive Gaussian noise, intensity units (SPEC §9)
  bool se_image = true;
  // False: no BSE segments (an SE-only acquisition): no shadow rays, the BSE maps and images
  // are empty.
  bool bse_images = true;
  SeOptions se;
  double shadow_offset_um = 1e-3;  // shadow rays start this far off the surface
  // Skip a segment's remaining rays when its 16 probe rays are all unhidden (see
  // SegmentShadowSampler): faster, slightly biased toward no shadow (bench/README.md
  // "Simulator").
  bool shadow_early_out = false;
  std::uint64_t seed = 1;

  void Check(std::string_view prefix = {}) const;
};

struct ViewTruth {
  FloatImage depth;                         // z-depth (scene units), NaN where the ray hits nothing
  FloatImage normal_x, normal_y, normal_z;  // world unit normals, NaN where nothing
  std::vector<FloatImage> occluded;         // o_i per segment, 0..1
  std::vector<FloatImage> shadow;           // ψ̄_i = o_i·max(F_i − c_i, 0)
  std::vector<FloatImage> shadow_free;      // F_i(n̄; Φ̄)
  std::vector<ByteImage> segments;          // b′ = F − ψ̄ + N(0, σ²), clamped, 8 bits
  std::optional<ByteImage> se;
};

// Renders view `view_index` (it seeds the noise). If `visible` is given (one flag per mesh
// triangle) the triangles hit by a primary ray are flagged.
ViewTruth RenderView(const RayCaster& scene, const Camera& camera, int view_index,
                     const ViewRenderOptions& options,
                     std::vector<std::atomic<std::uint8_t>>* visible = nullptr);

}  // namespace semfield
