#include "semfield/eval/bse_metrics.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "semfield/core/error.h"

namespace semfield {

double BseModelError(const BseForwardModel& model, const BseParameters& truth,
                     const BseParameters& estimate, int T) {
  if (T < 1) ThrowSettingError("eval.bse_angles", "must be at least 1");
  const int K = model.SegmentCount();
  if (truth.SegmentCount() != K || estimate.SegmentCount() != K)
    throw InputError("E_BSE: the parameter sets have " + std::to_string(truth.SegmentCount()) +
                     " and " + std::to_string(estimate.SegmentCount()) +
                     " segments, the detector " + std::to_string(K));
  double sum = 0;
  for (int i = 0; i < K; ++i) {
    const double phi = model.AzimuthRad(i);
    for (int q = 0; q < T; ++q) {
      const double theta = (std::numbers::pi / 3) * q / T;
      sum +=
          std::abs(model.Evaluate(truth, i, theta, phi) - model.Evaluate(estimate, i, theta, phi));
    }
  }
  return sum / (static_cast<double>(K) * T);
}

double ShadowScore(const std::vector<std::vector<FloatImage>>& truth,
                   const std::vector<std::vector<FloatImage>>& estimate) {
  if (truth.size() != estimate.size() || truth.empty())
    throw InputError("S_shadow: " + std::to_string(truth.size()) + " true and " +
                     std::to_string(estimate.size()) + " estimated views");
  double sum = 0;
  std::size_t terms = 0;
  for (std::size_t u = 0; u < truth.size(); ++u) {
    if (truth[u].size() != estimate[u].size())
      throw InputError("S_shadow: view " + std::to_string(u + 1) + " has different segment counts");
    for (std::size_t i = 0; i < truth[u].size(); ++i) {
      const FloatImage& a = truth[u][i];
      const FloatImage& b = estimate[u][i];
      if (a.rows() != b.rows() || a.cols() != b.cols())
        throw InputError("S_shadow: view " + std::to_string(u + 1) + " segment " +
                         std::to_string(i + 1) + " maps differ in size");
      double difference = 0, total = 0;
      for (Eigen::Index p = 0; p < a.size(); ++p) {
        const double x = a.data()[p], y = b.data()[p];
        if (std::isnan(x) || std::isnan(y)) continue;
        difference += std::abs(x - y);
        total += x + y;
      }
      sum += total > 0 ? difference / total : 0.0;
      ++terms;
    }
  }
  return 100.0 * (1.0 - sum / terms);
}

}  // namespace semfield
