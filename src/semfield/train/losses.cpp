#include "semfield/train/losses.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace semfield {
namespace {

double Sign(double x) { return (x > 0) - (x < 0); }

// Unbiased variance and its gradient 2(x_i − mean)/(K − 1), added times weight.
double Variance(const std::vector<double>& x, double weight, std::vector<double>& d_x) {
  const size_t K = x.size();
  if (K < 2) return 0;
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / K;
  double var = 0;
  for (double v : x) var += (v - mean) * (v - mean);
  for (size_t i = 0; i < K; ++i) d_x[i] += weight * 2 * (x[i] - mean) / (K - 1);
  return var / (K - 1);
}

}  // namespace

double DepthLoss(std::span<const float> rendered, std::span<const float> target,
                 std::span<const float> confidence, double weight, std::span<float> d_rendered) {
  std::int64_t valid = 0;
  for (float t : target) valid += !std::isnan(t);
  double loss = 0;
  for (size_t r = 0; r < rendered.size(); ++r) {
    d_rendered[r] = 0;
    if (std::isnan(target[r])) continue;
    const double w = 0.01 + 0.99 * confidence[r];
    const double diff = rendered[r] - target[r];
    loss += w * std::abs(diff);
    d_rendered[r] = static_cast<float>(weight * w * Sign(diff) / valid);
  }
  return valid ? loss / valid : 0.0;
}

void DepthConfidences(DepthConfidence mode, std::span<const float> coarse,
                      std::span<const float> target, std::span<const float> rendered_depth,
                      std::span<const Eigen::Vector3d> rendered_normal, std::span<const Ray> rays,
                      std::span<float> out) {
  auto raised = [&](size_t r) {
    return std::max(coarse[r],
                    static_cast<float>(std::abs(rendered_normal[r].dot(rays[r].direction))));
  };
  for (size_t r = 0; r < out.size(); ++r) {
    switch (mode) {
      case DepthConfidence::kCoarse:
        out[r] = coarse[r];
        break;
      case DepthConfidence::kCoarseOrRendered:
        out[r] = raised(r);
        break;
      case DepthConfidence::kCoarseOrRenderedBehind:
        out[r] = rendered_depth[r] > target[r] ? raised(r) : coarse[r];
        break;
      case DepthConfidence::kNone:
        out[r] = 1.0f;
        break;
    }
  }
}

double EikonalLoss(std::span<const float> gradient, double weight, std::span<float> d_gradient) {
  const size_t n = gradient.size() / 3;
  if (n == 0) return 0;
  double loss = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d g(gradient[3 * i], gradient[3 * i + 1], gradient[3 * i + 2]);
    const double norm = g.norm();
    loss += (norm - 1) * (norm - 1);
    if (norm > 0) {
      const Eigen::Vector3d d = weight * 2 * (norm - 1) / (norm * n) * g;
      for (int c = 0; c < 3; ++c) d_gradient[3 * i + c] += static_cast<float>(d[c]);
    }
  }
  return loss / n;
}

double SparsityLoss(std::span<const float> sdf, double weight, std::span<float> d_sdf) {
  const size_t n = sdf.size();
  if (n == 0) return 0;
  double loss = 0;
  for (size_t i = 0; i < n; ++i) {
    const double e = std::exp(-std::abs(static_cast<double>(sdf[i])));
    loss += e;
    d_sdf[i] += static_cast<float>(-weight * Sign(sdf[i]) * e / n);
  }
  return loss / n;
}

double BseRegularizer(const BseParameters& params, double weight, BseParameters& d_params) {
  return Variance(params.d, weight, d_params.d) + Variance(params.c, weight, d_params.c) +
         Variance(params.e, weight, d_params.e);
}

BseLossResult BseLoss(std::span<const BseRay> rays, const BseForwardModel& model,
                      const BseParameters& params, const BseLossOptions& options, double weight,
                      std::span<float> d_normal, BseParameters& d_params) {
  const int K = model.SegmentCount();
  BseLossResult result;
  result.total = static_cast<std::int64_t>(rays.size()) * K;
  // Two passes: the mean needs the count of kept pairs before gradients are scaled.
  struct Pair {
    double residual;
    Eigen::Vector3d dF_dn;
    BseParameterGradient dF_dparams;
  };
  // The forward model per pair in parallel (the step's largest serial part before); the
  // sums below stay in ray order, so the loss and gradients do not depend on the threads.
  std::vector<Pair> pairs(rays.size() * K);
  std::vector<std::uint8_t> keep(rays.size() * K, 0);
  std::int64_t kept = 0;
#pragma omp parallel for schedule(static) reduction(+ : kept)
  for (std::int64_t r = 0; r < static_cast<std::int64_t>(rays.size()); ++r) {
    const BseRay& ray = rays[r];
    if (!(ray.normal.squaredNorm() > 0)) continue;
    if (!ComputeBseAngles(ray.normal, *ray.R_w2c).Valid()) continue;
    for (int i = 0; i < K; ++i) {
      if (ray.predicted_shadow >> i & 1u) continue;
      Pair& p = pairs[r * K + i];
      const double F = model.Evaluate(params, i, ray.normal, *ray.R_w2c, &p.dF_dn, &p.dF_dparams);
      p.residual = F - ray.observed[i];
      const double gain = options.signed_d ? params.d[i] : std::abs(params.d[i]);
      if (options.shadow_mask && !(std::abs(p.residual) < options.shadow_alpha * gain)) continue;
      keep[r * K + i] = 1;
      ++kept;
    }
  }
  result.kept = kept;
  for (size_t r = 0; r < rays.size(); ++r) {
    Eigen::Vector3d d_n = Eigen::Vector3d::Zero();
    for (int i = 0; i < K; ++i) {
      if (!keep[r * K + i]) continue;
      const Pair& p = pairs[r * K + i];
      result.loss += std::abs(p.residual);
      const double g = weight * Sign(p.residual) / result.kept;
      d_n += g * p.dF_dn;
      d_params.c[i] += g * p.dF_dparams.c;
      d_params.d[i] += g * p.dF_dparams.d;
      if (!options.simplified) {
        d_params.e[i] += g * p.dF_dparams.e;
        for (int k = 0; k < 4; ++k) d_params.p[k] += g * p.dF_dparams.p[k];
      }
    }
    for (int c = 0; c < 3; ++c) d_normal[3 * r + c] = static_cast<float>(d_n[c]);
  }
  if (result.kept) result.loss /= result.kept;
  return result;
}

double NormalTargetLoss(std::span<const Eigen::Vector3d> rendered, std::span<const float> target,
                        double weight, std::span<float> d_normal) {
  std::int64_t used = 0;
  for (std::size_t r = 0; r < rendered.size(); ++r) used += !std::isnan(target[3 * r]);
  double loss = 0;
  for (std::size_t r = 0; r < rendered.size(); ++r) {
    for (int k = 0; k < 3; ++k) d_normal[3 * r + k] = 0.0f;
    if (std::isnan(target[3 * r])) continue;
    for (int k = 0; k < 3; ++k) {
      const double diff = rendered[r][k] - target[3 * r + k];
      loss += std::abs(diff) / used;
      d_normal[3 * r + k] = static_cast<float>(weight * Sign(diff) / used);
    }
  }
  return loss;
}

}  // namespace semfield
