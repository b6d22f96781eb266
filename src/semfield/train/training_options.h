#pragma once
// Every setting of the model and its training (SPEC §3–§7), with the SPEC defaults.
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "semfield/core/enum_names.h"
#include "semfield/core/scene_box.h"
#include "semfield/field/sdf_field.h"
#include "semfield/render/occupancy_grid.h"
#include "semfield/render/ray_marcher.h"
#include "semfield/train/losses.h"
#include "semfield/train/predicted_shadows.h"
#include "semfield/train/schedule.h"
#include "semfield/train/solid_prior.h"

namespace semfield {

// How surface gradients are drawn from the BSE signal (SPEC §6 and its ablations).
enum class GradientMode {
  kFull,        // the self-calibrated model, learned jointly (NFH-SEM)
  kSimplified,  // g ≡ 1, e ≡ 0: the pure sin θ·cos(φ − φ_i) difference model
  kSingleView,  // no forward model: per-view normal targets from difference-over-sum ratios
};
template <>
struct EnumNames<GradientMode> {
  static constexpr std::string_view kWhat = "gradient mode";
  static constexpr EnumName<GradientMode> kNames[] = {{GradientMode::kFull, "full"},
                                                      {GradientMode::kSimplified, "simplified"},
                                                      {GradientMode::kSingleView, "single-view"}};
};

template <>
struct EnumNames<DepthConfidence> {
  static constexpr std::string_view kWhat = "depth confidence";
  static constexpr EnumName<DepthConfidence> kNames[] = {
      {DepthConfidence::kCoarse, "coarse"},
      {DepthConfidence::kCoarseOrRendered, "coarse-or-rendered"},
      {DepthConfidence::kCoarseOrRenderedBehind, "coarse-or-rendered-behind"},
      {DepthConfidence::kNone, "none"}};
};

struct TrainingOptions {
  int steps = 3000;
  std::uint64_t seed = 0;
  FieldOptions field;
  MarchOptions march;
  // When positive, Δ is at most this many pixel footprints at the scene box's centre
  // (MarchStep). SPEC's Δ spans ≈ 6 pixels of a full-size view but under 2 of a 256-px one;
  // 3 pixels helps the full-size terrace and costs the full-size pollen, at the same sample
  // budget (bench/README.md "Accuracy"), so SPEC's Δ stays the default.
  double step_pixels = 0.0;
  OccupancyOptions occupancy;
  RayBudgetOptions rays;
  LearningRateSchedule schedule;  // its total_steps follows `steps`
  CosAnneal anneal;
  // Loss weights; unset: the defaults of the dataset's specimen class (SPEC §7), see WeightsFor.
  std::optional<LossWeights> weights;
  GradientMode gradient_mode = GradientMode::kFull;
  bool shadow_mask = true;                   // the adaptive shadow mask (SPEC §7)
  PredictedShadowOptions predicted_shadows;  // ours, from L_BSE's start (predicted_shadows.h)
  SolidPriorOptions solid_prior;             // ours (solid_prior.h)
  int bse_start_step = 1000;                 // L_BSE and L_reg enter; Φ unfrozen
  int shadow_mask_start_step = 2000;
  double initial_variance = 0.3;  // s = exp(10·v), v starts here (s = 20)
  double s_learning_rate = 0.001;
  // L_depth composites its rays with s no sharper than this over the march step Δ (s then
  // learns from L_BSE alone); 0: with the learned s (SPEC, the reference). Once the logistic
  // density is narrower than a step, L_depth's pull on the surface, unbiased on average, falls
  // on the few rays with a sample within ~3/s of the crossing (a fifth of them at s·Δ = 60:
  // the compositing test), a few large pulls against L_BSE's smooth one; and L_depth itself
  // drives s up. On the single-axis tube knot (256×192) s went 63 → 1254 (s·Δ = 59), the
  // depth loss ×2.9 and the mesh 0.8 µm outside the truth all round; at s·Δ ≤ 20 s stays at
  // the bound, the depth loss flat and the Chamfer 0.602 → 0.411 µm (10: 0.448, the two-series
  // run's 0.379 → 0.452; docs/reconstruction.md "A run that runs away from its coarse depth").
  // The terrace, pollen and SiC end below it (s·Δ 3–8), the woodpile at it, all unchanged.
  double depth_max_s_times_step = 20.0;
  double bse_learning_rate = 0.01;  // from bse_start_step; 0 before
  bool lazy_adam = true;            // AdamOptions::lazy_rows
  // Choices of the public reference implementation, each behind a setting (`preset=reference`
  // sets them all; bench/README.md "Accuracy" measures each against ours).
  // L_depth's mean over the rays that got samples as well as a target (ours: every ray with a
  // target, so a ray that finds no occupied cell dilutes the term).
  bool depth_mean_over_sampled_rays = false;
  DepthConfidence depth_confidence = DepthConfidence::kCoarse;  // L_depth's conf (losses.h)
  // The BSE learning rate decays from its full value at bse_start_step (the reference's
  // chained scheduler: 0.01·γ^(k − 1000)); ours follows the global factor, 0.63× that.
  bool bse_lr_restart = false;
  // The adaptive mask compares with α·d_i, signed, so a segment with d_i < 0 drops out
  // entirely (ours: α·|d_i|).
  bool shadow_mask_signed_d = false;
  // AdamW's weight decay on s and Φ too (ours: the field's groups only; shrinking a gain
  // toward 0 has no physical meaning).
  bool decay_all_groups = false;
  // Φ starts from the dataset's detector guess (scene.yaml detector_guess, from
  // `semfield coarse`) when it has one, else from SPEC §6's c = 0.5, d = e = p = 0. The
  // gradient-mode ablations always start from SPEC's.
  bool detector_guess = true;
  double training_half_extent = 5.0;  // SPEC §3: the box's largest half-extent in training units
  SceneBoxOptions scene_box;

  // The weights a run uses: `weights`, or the specimen class's defaults when unset.
  LossWeights WeightsFor(SpecimenClass specimen) const;
  // The settings that give a training state its meaning (the settings table's rows that a
  // checkpoint records), named as Check names them, with their values (`weights`: the
  // resolved ones). A checkpoint records them; a resume must match them.
  std::map<std::string, std::string> StateSettings(const LossWeights& weights) const;
  void Check() const;  // InputError naming the setting by its key (train.steps, field.levels, ...)

  // Samples of the longest ray at march step `step`: the training box's diagonal, at most 2√3
  // half-extents.
  double LongestRaySamples(double step) const {
    return std::ceil(2 * std::sqrt(3.0) * training_half_extent / step) + 2;
  }
};

}  // namespace semfield
