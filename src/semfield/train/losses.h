#pragma once
// The loss terms of SPEC §7, each with its closed-form gradient. Every function returns the
// unweighted term and writes (or, for per-sample terms, adds) weight × ∂term/∂input, so the
// trainer passes λ once and sums.
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "semfield/core/camera.h"
#include "semfield/physics/bse_model.h"

namespace semfield {

// L_depth = mean over rays with a target of (0.01 + 0.99·conf)·|D̂ − D|; a NaN target means
// no coarse depth. d_rendered[r] = weight·∂L/∂D̂_r (0 for rays without a target).
double DepthLoss(std::span<const float> rendered, std::span<const float> target,
                 std::span<const float> confidence, double weight, std::span<float> d_rendered);

// What L_depth's conf is. SPEC's is the coarse surface's |cos| to the ray at the target
// pixel: it turns a ray's depth residual into the surface's offset along its normal, right
// for small residuals on a smooth surface. At a silhouette it is not: a ray whose target is
// the particle's grazing side (conf ≈ 0) but that renders the substrate behind costs a tenth
// of what a ray whose target is that substrate (conf ≈ 1) costs for rendering the side, so
// any push moves silhouettes inward (bench/README.md "Accuracy").
// Raising the weight both ways has a cost: a target too deep (coarse noise, a hole's edge) that
// the rendered frontal surface sits in front of then weighs fully, and the field carves a
// tunnel toward it (the suite's pollen from the worse start). kCoarseOrRenderedBehind raises it
// only where the field renders beyond the target, i.e. lacks material the target shows: no
// tunnel, but a weight that depends on the residual's sign fits a quantile of noisy targets,
// and noisy starts grow outward. Neither is the default.
enum class DepthConfidence {
  kCoarse,                  // SPEC §7: the coarse surface's |cos|
  kCoarseOrRendered,        // the larger of that and the rendered normal's |cos| to the ray
  kCoarseOrRenderedBehind,  // that larger one where the rendered depth lies beyond the target
  kNone,                    // conf = 1 on every ray
};

// Per ray, the conf L_depth weighs it by: the coarse confidence, raised (kCoarseOrRendered;
// kCoarseOrRenderedBehind where rendered_depth > target) to |n̂·d| of the rendered normal and
// the ray's direction (n̂ = 0 where nothing was rendered), or 1 (kNone). The result is a
// weight, not differentiated.
void DepthConfidences(DepthConfidence mode, std::span<const float> coarse,
                      std::span<const float> target, std::span<const float> rendered_depth,
                      std::span<const Eigen::Vector3d> rendered_normal, std::span<const Ray> rays,
                      std::span<float> out);

// L_eik = mean over samples of (‖∇f‖ − 1)²; gradients: 3 floats per sample, xyz.
// Adds weight·∂L/∂(∇f) to d_gradient.
double EikonalLoss(std::span<const float> gradient, double weight, std::span<float> d_gradient);

// L_sparse = mean over samples of exp(−|f|). Adds weight·∂L/∂f to d_sdf.
double SparsityLoss(std::span<const float> sdf, double weight, std::span<float> d_sdf);

// L_reg = Var(d) + Var(c) + Var(e) across segments (unbiased). Adds weight·∂L/∂Φ to d_params
// (a BseParameters used as a gradient of the same shape).
double BseRegularizer(const BseParameters& params, double weight, BseParameters& d_params);

// One ray's share of L_BSE: the rendered world normal n̂, the view's rotation and the K
// observed (blurred, [0, 1]) segment values.
struct BseRay {
  Eigen::Vector3d normal;
  const Eigen::Matrix3d* R_w2c;
  const float* observed;               // K values
  std::uint32_t predicted_shadow = 0;  // bit i: segment i predicted in shadow (left out)
};

struct BseLossOptions {
  bool shadow_mask = false;  // adaptive mask |F − b| < α·|d_i| (SPEC §7, from step 2000)
  double shadow_alpha = 0.25;
  bool signed_d = false;  // compare with α·d_i rather than α·|d_i| (the reference's rule)
  // `simplified` gradient mode (SPEC §6): g ≡ 1 and e ≡ 0, i.e. their gradients are dropped
  // and the caller keeps them at zero.
  bool simplified = false;
};

struct BseLossResult {
  double loss = 0;        // mean |F − b| over kept (ray, segment) pairs
  std::int64_t kept = 0;  // pairs inside θ < 60° (and outside the shadow masks)
  std::int64_t total = 0;
};

// Writes weight·∂L/∂n̂ per ray into d_normal (3 per ray) and adds weight·∂L/∂Φ to d_params.
BseLossResult BseLoss(std::span<const BseRay> rays, const BseForwardModel& model,
                      const BseParameters& params, const BseLossOptions& options, double weight,
                      std::span<float> d_normal, BseParameters& d_params);

// The single-view ablation's term in place of L_BSE (SPEC §6): mean over rays with a target of
// the L1 distance Σ_k |n̂_k − t_k| between rendered normal and target normal (3 floats per
// ray; NaN: no target). Writes weight·∂L/∂n̂ into d_normal (3 per ray; 0 without a target).
double NormalTargetLoss(std::span<const Eigen::Vector3d> rendered, std::span<const float> target,
                        double weight, std::span<float> d_normal);

}  // namespace semfield
