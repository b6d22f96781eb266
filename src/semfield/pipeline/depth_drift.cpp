#include "semfield/pipeline/depth_drift.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "semfield/pipeline/reconstruction_outputs.h"

namespace semfield {
std::string DepthLossDrift::Describe() const {
  return fmt::format(
      "the depth loss went from {:.4g} at step {} (the BSE term settled in; {:.4g} before it) to "
      "{:.4g} at step {} (×{:.1f}), while the BSE loss went from {:.4g} to {:.4g}",
      settled, settled_step, before, now, step, now / settled, bse_entered, bse_now);
}

DepthLossWatch::DepthLossWatch(int bse_start_step, int window)
    : bse_start_step_(bse_start_step), window_(std::max(1, window)) {}

void DepthLossWatch::Add(int step, double depth, double bse) {
  if (!std::isfinite(depth) || !std::isfinite(bse)) return;
  const Losses losses{step, depth, bse};
  if (step < bse_start_step_) {
    before_.push_back(losses);
    if (static_cast<int>(before_.size()) > window_) before_.pop_front();
    return;
  }
  ++steps_with_bse_;
  if (static_cast<int>(first_.size()) < window_)
    first_.push_back(losses);
  else if (static_cast<int>(settled_.size()) < window_)
    settled_.push_back(losses);
  last_.push_back(losses);
  if (static_cast<int>(last_.size()) > window_) last_.pop_front();
}

void DepthLossWatch::AddHistory(const LossHistoryTable& history) {
  const std::vector<double> steps = history.Column("step"), depth = history.Column("depth"),
                            bse = history.Column("bse");
  if (depth.size() != steps.size() || bse.size() != steps.size()) return;
  for (std::size_t k = 0; k < steps.size(); ++k)
    if (std::isfinite(steps[k])) Add(static_cast<int>(steps[k]), depth[k], bse[k]);
}

std::optional<DepthLossDrift> DepthLossWatch::Drift() const {
  if (static_cast<int>(before_.size()) < window_ || steps_with_bse_ < 3 * window_)
    return std::nullopt;
  // Medians over windows: a single noisy batch moves none of them.
  auto median = [](const std::deque<Losses>& window, double Losses::*loss) {
    std::vector<double> values;
    for (const Losses& l : window) values.push_back(l.*loss);
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    return values[values.size() / 2];
  };
  DepthLossDrift drift;
  drift.before_step = before_.back().step;
  drift.before = median(before_, &Losses::depth);
  drift.settled_step = settled_.back().step;
  drift.settled = median(settled_, &Losses::depth);
  drift.step = last_.back().step;
  drift.now = median(last_, &Losses::depth);
  drift.bse_entered = median(first_, &Losses::bse);
  drift.bse_now = median(last_, &Losses::bse);
  return drift;
}

}  // namespace semfield
