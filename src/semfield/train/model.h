#pragma once
// The learned state of a reconstruction and what can be drawn from it: the SDF field
// (SPEC §4), NeuS's s (§5), the BSE forward model's Φ (§6) and the occupancy grid, over the
// training scene of one dataset. Rendering is const and deterministic (no jitter); changing
// the state is the Trainer's job.
#include <array>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/memory_budget.h"
#include "semfield/core/sdf_function.h"
#include "semfield/field/adam.h"
#include "semfield/field/parameter_store.h"
#include "semfield/field/sdf_field.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/physics/bse_model.h"
#include "semfield/render/compositing.h"
#include "semfield/render/occupancy_grid.h"
#include "semfield/train/training_options.h"
#include "semfield/train/training_views.h"

namespace semfield {

struct RenderedRay {
  float depth = 0;  // distance along the ray, training units
  float opacity = 0;
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit, world
};

struct ViewMapOptions {
  int stride = 1;           // every stride-th pixel of the view
  bool shadow_mask = true;  // the mask maps apply the adaptive shadow mask (SPEC §7)
  double shadow_alpha = 0.25;
};

// SPEC §8 per-view outputs of a trained reconstruction, at every `stride`-th pixel.
struct ViewMaps {
  int index = 0;
  FloatImage z_depth;  // scene units, NaN where the ray found no surface
  FloatImage opacity;
  std::array<FloatImage, 3> normal;   // world normal x, y, z
  std::vector<FloatImage> predicted;  // F_i(n̂; Φ̂) per segment, NaN where θ ≥ 60°
  std::vector<FloatImage> shadow;     // ψ̂_i = |F_i(n̂; Φ̂) − b_i| (NaN without BSE images)
  std::vector<FloatImage>
      mask;  // 1 where the pair would enter L_BSE (θ < 60°, outside both shadow masks)
};

// With `surface` (the extracted zero level set, training coordinates), for the maps at full
// image size, each ray is composited only near where it first meets that surface (a ray that
// misses it gets opacity 0). Near a surface crossed at |cos θ| the transmittance is
// T ≈ σ(s·f) with f ≈ |cos θ|·(distance to the surface), so the window reaches as far on
// either side as T takes to come within a tenth of kSurfaceWindowLeak of 1 and of 0, plus
// one step, and at most kSurfaceWindowSteps steps. A ray the window did not absorb, or that
// entered it with more than kSurfaceWindowLeak of its light already lost (a blurry field,
// a grazing ray), is composited again, from the box's entry to its exit.
inline constexpr int kSurfaceWindowSteps = 12;
inline constexpr float kSurfaceWindowLeak = 1e-3f;
// The smallest |cos θ| a surface window is sized for, and a cast ray trusted at: at a more
// grazing crossing the window reaches its longest and the ray is likely composited again.
inline constexpr float kGrazingCosine = 0.05f;

// The memory RenderViewMaps takes for one view of this dataset at this stride: its rays,
// the maps, and one rendering batch of samples.
MemoryEstimate EstimateViewMapMemory(const TrainingOptions& options, const Dataset& dataset,
                                     int stride);

class Model {
 public:
  // The dataset must outlive the model (the scene's views point into it). Reads the options'
  // field, march and step_pixels, occupancy, anneal, initial_variance, scene box and
  // training_half_extent, and gradient_mode (single-view needs the per-view normal targets).
  Model(const Dataset& dataset, const TrainingOptions& options);
  ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const Dataset& dataset() const { return dataset_; }
  const TrainingScene& scene() const { return scene_; }
  const SdfField& field() const { return *field_; }
  SdfField& field() { return *field_; }
  // The field's f(x), training coordinates, with scratch buffers of its own (shared by the
  // function's copies: one call at a time), or the caller's (which must outlive it).
  SdfFunction Sdf() const;
  SdfFunction Sdf(FieldScratch& scratch) const;
  double s() const;                                  // NeuS's s = exp(10·v)
  double march_step() const { return march_.step; }  // Δ of this scene (MarchStep)
  const BseForwardModel& bse_model() const { return bse_model_; }
  BseParameters bse_parameters() const;  // Φ
  const OccupancyGrid& occupancy() const { return occupancy_; }
  OccupancyGrid& occupancy() { return occupancy_; }

  // The training step the model has reached: it sets the cos-anneal ratio (SPEC §5) with
  // which the model renders.
  int step() const { return step_; }
  void set_step(int step) { step_ = step; }
  NeusSettings neus() const;

  // One flat store: the field's groups, "variance" (v, with s = exp(10·v)) and "bse" (Φ as
  // [c (K), d (K), e (K), p₁..p₄]).
  ParameterStore& parameters() { return store_; }
  const ParameterStore& parameters() const { return store_; }
  ParameterGroupId variance_group() const { return variance_group_; }
  ParameterGroupId bse_group() const { return bse_group_; }
  // Adds ∂L/∂Φ to the "bse" group's gradients.
  void AddBseGradient(const BseParameters& gradient);

  // The model's files in `folder`: params.bin (the store, and the optimiser's moments when one
  // is given: parameter_file.h) and occupancy.bin (OccupancyGrid::State). Load checks that
  // they fit this model and changes nothing when they do not (InputError naming the file).
  // The step is not part of them (the trainer's state holds it).
  void Save(const std::filesystem::path& folder, const AdamW* optimiser = nullptr) const;
  void Load(const std::filesystem::path& folder, AdamW* optimiser = nullptr);

  // Depth, opacity and normal along rays in training coordinates, marched and composited as
  // in training, in batches to bound memory; `surface`: see kSurfaceWindowSteps.
  std::vector<RenderedRay> RenderRays(std::span<const Ray> rays,
                                      const RayCaster* surface = nullptr) const;
  // The surface's depth and normal along rays that meet `surface` (the extracted zero level
  // set, training coordinates) cleanly: the field's zero crossing, one Newton step from the
  // mesh's hit, and the field's normal there, with opacity 1. That is what compositing
  // converges to as the surface sharpens (NeuS's weights peak at the crossing), from one field
  // evaluation a ray instead of a window of samples, and without compositing's blur of
  // gradients up to a step off the surface. A ray that misses gets opacity 0; one whose
  // crossing the mesh does not pin down (the field's zero more than half a step from the hit,
  // a crossing from inside or grazer than kGrazingCosine) is composited near the surface
  // (RenderRays).
  std::vector<RenderedRay> CastRays(std::span<const Ray> rays, const RayCaster& surface) const;
  // Cast onto `surface` (CastRays) once the field is sharp (SharpAtTheStep), composited
  // otherwise (RenderRays, within windows near `surface` if given).
  ViewMaps RenderViewMaps(int view, const ViewMapOptions& options,
                          const RayCaster* surface = nullptr) const;
  // Whether NeuS's logistic density is narrower than the march resolves: its standard
  // deviation π/(√3·s) under half a step. Then compositing's weights fall on one or two
  // samples, so its depth snaps to them and its normal mixes gradients up to a step off the
  // surface, and the zero crossing is the better estimate of both; before, the composite
  // spreads over several samples and the zero level set of a field that is still blurry
  // lies off the surface its rendering fits.
  bool SharpAtTheStep() const;

 private:
  const Dataset& dataset_;
  TrainingScene scene_;
  MarchOptions march_;
  CosAnneal anneal_;
  ParameterStore store_;
  std::unique_ptr<SdfField> field_;
  ParameterGroupId variance_group_, bse_group_;
  OccupancyGrid occupancy_;
  BseForwardModel bse_model_;
  int step_ = 0;
};

}  // namespace semfield
