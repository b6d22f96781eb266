#pragma once
// The NFH-SEM optimisation (SPEC §5–§7): one Step() samples rays across all views, marches
// them, evaluates the field with its input gradient, composites depth and normal, applies
// the losses, and back-propagates through the renderer and the field into one AdamW step.
// Sampling, rendering, losses and the optimiser live in their own modules; this class only
// drives them and owns the state a checkpoint must keep.
#include <cstdint>
#include <filesystem>
#include <memory>

#include "semfield/field/adam.h"
#include "semfield/field/parameter_store.h"
#include "semfield/field/sdf_field.h"
#include "semfield/physics/bse_model.h"
#include "semfield/render/occupancy_grid.h"
#include "semfield/train/reconstruction_options.h"
#include "semfield/train/training_views.h"

namespace semfield {

struct StepStats {
  int step = 0;
  int rays = 0;
  std::int64_t samples = 0;
  double loss = 0;                                                          // weighted total
  double depth = 0, eikonal = 0, sparse = 0, bse = 0, reg = 0, normal = 0;  // unweighted terms
  double bse_kept_fraction = 0;  // of (ray, segment) pairs on BSE views
  double s = 0;
  double lr_factor = 0;
  double occupied_fraction = 0;
  double seconds = 0;
};

class Trainer {
 public:
  // The dataset must outlive the trainer (views point into it).
  Trainer(const Dataset& dataset, const ReconstructionOptions& options);
  ~Trainer();

  StepStats Step();
  int step() const { return step_; }
  bool Done() const { return step_ >= options_.steps; }

  // Checkpoint folder: params.bin (field, s, Φ and AdamW state), occupancy.bin, state.json
  // (written last). Loading checks that the three belong together and match the settings.
  void SaveCheckpoint(const std::filesystem::path& folder) const;
  void LoadCheckpoint(const std::filesystem::path& folder);

  const SdfField& field() const { return *field_; }
  const TrainingScene& scene() const { return scene_; }
  const LossWeights& weights() const { return weights_; }
  const ReconstructionOptions& options() const { return options_; }
  const BseForwardModel& bse_model() const { return bse_model_; }
  BseParameters bse_parameters() const;
  double s() const;
  const OccupancyGrid& occupancy() const { return occupancy_; }

 private:
  void UpdateOccupancy();

  const Dataset& dataset_;
  ReconstructionOptions options_;
  LossWeights weights_;
  TrainingScene scene_;
  ParameterStore store_;
  std::unique_ptr<SdfField> field_;
  ParameterGroupId variance_group_, bse_group_;
  AdamW adam_;
  OccupancyGrid occupancy_;
  RayBudget budget_;
  BseForwardModel bse_model_;
  int step_ = 0;
};

}  // namespace semfield
