#pragma once
// Step schedules of SPEC §5 and §7: the learning-rate factor, the cos-anneal ratio, the
// dynamic ray budget, and the loss weights by specimen class.
#include <cstdint>
#include <string_view>

#include "semfield/io/manifest.h"

namespace semfield {

// LR factor: linear from warmup_start to 1 over the first warmup_steps steps, then
// exponential decay that reaches final_factor at the last step (step total_steps − 1).
struct LearningRateSchedule {
  int total_steps = 3000;
  int warmup_steps = 500;
  double warmup_start = 0.01;
  double final_factor = 0.1;

  double Factor(int step) const;
  // total_steps is the run's step count, checked where that is set.
  void Check(std::string_view prefix = {}) const;
};

// a = min(1, step / end_step): 0 uses the half-relu "soft" cosine, 1 the true one.
struct CosAnneal {
  int end_step = 20000;
  double Ratio(int step) const;
  void Check(std::string_view prefix = {}) const;
};

// SPEC §5: start with initial_rays per step; after each step
// rays ← min(0.9·rays + 0.1·rays·(target_samples / samples_used), max_rays).
// target_samples defaults to ¼ of SPEC's 256 × 1024: it reaches the full budget's accuracy
// (the max_rays cap binds at both once rays end inside the solid) in far less time
// (measured: bench/README.md "Reconstruction").
struct RayBudgetOptions {
  int initial_rays = 256;
  int max_rays = 8192;
  std::int64_t target_samples = 64 * 1024;

  void Check(std::string_view prefix = {}) const;
};

class RayBudget {
 public:
  explicit RayBudget(const RayBudgetOptions& options);
  int rays() const { return static_cast<int>(rays_); }
  void Update(std::int64_t samples_used);
  // State for checkpoints.
  double state() const { return rays_; }
  void set_state(double rays) { rays_ = rays; }

 private:
  RayBudgetOptions options_;
  double rays_;
};

// The weights of L = λ₁·L_depth + λ₂·L_eik + λ₃·L_BSE + λ₄·L_reg + λ_s·L_sparse and the
// shadow-mask factor α (SPEC §7, from the supplement §2).
struct LossWeights {
  double depth = 0.5;
  double eikonal = 0.1;
  double bse = 1.0;
  double reg = 1.0;
  double sparse = 0.08;
  double shadow_alpha = 0.25;

  // TPL (and "other"): the TPL row; pollen and SiC: λ₁ = 0.1, λ_s = 0.02, α = 0.5.
  static LossWeights For(SpecimenClass specimen);
  void Check(std::string_view prefix = {}) const;
};

}  // namespace semfield
