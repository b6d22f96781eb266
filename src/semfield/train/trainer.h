#pragma once
// The NFH-SEM optimisation (SPEC §5–§7) of a Model. One Step() samples rays across all views,
// renders them (marching, the field with its input gradient, compositing), applies the
// losses and back-propagates through the renderer and the field into one AdamW step; each of
// these is a function of its own in trainer.cpp. The trainer owns what a checkpoint keeps
// beyond the model: the optimiser's moments and the ray budget.
#include <cstdint>
#include <filesystem>
#include <optional>

#include "semfield/core/memory_budget.h"
#include "semfield/field/adam.h"
#include "semfield/field/sdf_field.h"
#include "semfield/io/dataset_fingerprint.h"
#include "semfield/train/model.h"
#include "semfield/train/training_options.h"

namespace semfield {

// Wall-clock seconds of a step's parts, in the order they run (trainer.cpp); summed over a
// run in run.json, they show where its training time goes.
struct StepPhases {
  double occupancy = 0;  // the occupancy grid's refresh (every update_interval steps)
  double rays = 0;       // picking the rays and their targets; the solid prior's points
  double march = 0;      // marching the rays through the occupancy grid
  double field = 0;      // the field's f and ∇ₓf at the samples and solid points
  double losses = 0;     // compositing, the losses, and compositing's backward pass
  double field_backward = 0;
  double optimiser = 0;  // AdamW

  StepPhases& operator+=(const StepPhases& other);
};

struct StepStats {
  int step = 0;
  int rays = 0;
  std::int64_t samples = 0;
  double loss = 0;  // weighted total
  double depth = 0, eikonal = 0, sparse = 0, bse = 0, reg = 0, normal = 0,
         solid = 0;              // unweighted terms
  double bse_kept_fraction = 0;  // of (ray, segment) pairs on BSE views
  double s = 0;
  double lr_factor = 0;
  double occupied_fraction = 0;
  double seconds = 0;
  StepPhases phases;
};

// A step's samples are held to this many times render.target_samples (plus one ray's
// worth): the rays past that are dropped, which keeps the batch uniform (the rays are
// drawn at random) and bounds a step's memory by the target rather than by max_rays × the
// longest ray. The ray budget keeps samples near the target, so this seldom binds.
inline constexpr int kMostSamplesPerTarget = 2;

// The memory a model and its trainer take for these options and this dataset: the
// parameters with their gradients and moments, the occupancy grid, the training views and
// one step's rays and samples at their bounds.
MemoryEstimate EstimateTrainingMemory(const TrainingOptions& options, const Dataset& dataset);

class Trainer {
 public:
  // The model must outlive the trainer; `options` are those the model was built with.
  Trainer(Model& model, const TrainingOptions& options);

  StepStats Step();
  int step() const { return model_.step(); }
  bool Done() const { return step() >= options_.steps; }

  const Model& model() const { return model_; }
  const TrainingOptions& options() const { return options_; }
  const LossWeights& weights() const { return weights_; }  // resolved for the specimen class

  // Checkpoint folder: the model's files (params.bin with the AdamW moments, occupancy.bin),
  // then state.json (step, optimiser step, ray budget, the dataset's fingerprint and the
  // state's settings, TrainingOptions::StateSettings). Loading checks that the files belong
  // together, that the dataset is the same and the settings too, but for `steps`, which may
  // grow (InputError listing every difference); after a failed load the trainer and its
  // model are to be discarded.
  void SaveCheckpoint(const std::filesystem::path& folder) const;
  void LoadCheckpoint(const std::filesystem::path& folder);
  // The step a checkpoint folder holds, from its state.json (written last, so a folder that
  // has one is complete unless its files were damaged); nullopt if it has none or an
  // unreadable one.
  static std::optional<int> CheckpointStep(const std::filesystem::path& folder);

 private:
  struct RayBatch;
  struct RenderedBatch;
  struct LossGradients;

  // NeuS's settings for L_depth's compositing: s no sharper than depth_max_s_times_step / Δ.
  NeusSettings DepthNeus() const;
  void UpdateOccupancy();
  RayBatch SampleRays() const;
  void Render(RayBatch& rays, RenderedBatch& rendered, StepPhases& phases);
  LossGradients ComputeLosses(const RayBatch& rays, const RenderedBatch& rendered,
                              StepStats& stats) const;
  void Backward(const RayBatch& rays, RenderedBatch& rendered, const LossGradients& losses,
                StepPhases& phases);

  Model& model_;
  TrainingOptions options_;
  MarchOptions march_;  // options_.march at the model's step (MarchStep)
  LossWeights weights_;
  AdamW adam_;
  RayBudget budget_;
  FieldBatch field_batch_;          // the pass of the current step; its buffers serve every step
  FieldScratch occupancy_scratch_;  // the occupancy refresh's field calls
  DatasetFingerprint dataset_fingerprint_;
};

// A checkpoint's model without its optimiser, for looking into a trained model: the checks of
// Trainer::LoadCheckpoint (the dataset and the settings are the checkpoint's; `options.steps`
// at least its step), then the field, s, Φ and the occupancy grid, the AdamW moments left in
// the file. Returns the checkpoint's step. `model` must have been built with `options`.
int LoadTrainedModel(const std::filesystem::path& checkpoint, const TrainingOptions& options,
                     Model& model);

}  // namespace semfield
