#pragma once
// AdamW over a ParameterStore (SPEC §7: β = (0.9, 0.99), ε = 1e−15, weight decay 0.01),
// with each group's own learning rate and weight decay.
//
// Lazy groups (ParameterGroupOptions::row_width > 0, the hash grid): a step updates only
// the rows whose touched flag is set, i.e. rows some sample of the batch interpolated from.
// An untouched row keeps its value and both moments exactly: no moment decay and no weight
// decay that step. Touched rows get the ordinary AdamW update, with the bias correction of
// the global step count (as torch.optim.SparseAdam does), so a row first reached at a late
// step starts with a damped update of (1 − β₁)·g / sqrt((1 − β₂)·g²) instead of the full
// ±lr. On the GPU the reference updates every row; with touched-rows-only updates a step
// costs in proportion to the rows a batch reaches, not to the 14 M floats of the table, and
// rows that see no samples do not drift under weight decay and stale momentum.
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "semfield/field/parameter_store.h"

namespace semfield {

struct AdamOptions {
  double beta1 = 0.9;
  double beta2 = 0.99;
  double epsilon = 1e-15;
  // false: every row of a lazy group is updated every step, as the reference's GPU
  // optimiser does (for measuring what the lazy update changes).
  bool lazy_rows = true;

  void Check(std::string_view prefix = {}) const;  // 0 ≤ β < 1, ε > 0
};

class AdamW {
 public:
  explicit AdamW(const AdamOptions& options = {});

  // One update of every group from the store's gradients, with learning rate
  // lr_factor × the group's learning rate. The step consumes the gradients: it leaves them
  // zero and the touched flags clear, as store.ZeroGradients() would (one pass over the
  // touched rows instead of two). Groups added to the store since the last step start
  // with zero moments.
  void Step(ParameterStore& store, double lr_factor = 1.0);

  const AdamOptions& options() const { return options_; }
  int64_t step_count() const { return step_; }

  // Optimiser state in the store's flat layout, for save and load (parameter_file.h).
  std::span<const float> first_moment() const { return m_; }
  std::span<const float> second_moment() const { return v_; }
  void SetState(int64_t step, std::vector<float> first_moment, std::vector<float> second_moment);

 private:
  AdamOptions options_;
  int64_t step_ = 0;
  std::vector<float> m_;
  std::vector<float> v_;
};

}  // namespace semfield
