#include "semfield/eval/view_metrics.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "semfield/core/statistics.h"
#include "semfield/geometry/ray_caster.h"

namespace semfield {
ViewSurfaceMetrics CompareInView(const TriangleMesh& mesh, const Camera& camera,
                                 const FloatImage& true_depth,
                                 const std::array<FloatImage, 3>& true_normal,
                                 double max_incidence_deg) {
  const int H = camera.height(), W = camera.width();
  if (true_depth.rows() != H || true_depth.cols() != W)
    throw std::invalid_argument("CompareInView: the truth's depth is not the view's size");
  for (const FloatImage& n : true_normal)
    if (n.rows() != H || n.cols() != W)
      throw std::invalid_argument("CompareInView: the truth's normals are not the view's size");
  ViewSurfaceMetrics out;
  out.max_incidence_deg = max_incidence_deg;
  const double cos_range = std::cos(max_incidence_deg * std::numbers::pi / 180);
  const Eigen::Vector3d towards_camera = -camera.ViewDirection();
  const RayCaster caster(mesh, false);
  std::vector<double> errors(static_cast<std::size_t>(H) * W, -1), estimated(errors.size()),
      truth(errors.size());
#pragma omp parallel for schedule(dynamic, 4)
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const Eigen::Vector3d n(true_normal[0](r, c), true_normal[1](r, c), true_normal[2](r, c));
      if (!std::isfinite(true_depth(r, c)) || !n.allFinite() || n.isZero()) continue;
      const Eigen::Vector3d n_true = n.normalized();
      if (n_true.dot(towards_camera) < cos_range) continue;
      const Ray ray = camera.PixelCentreRay(c, r);
      const RayHit hit = caster.Intersect(ray);
      if (!hit.Hit()) continue;
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      const double cos_error = std::clamp(hit.normal.dot(n_true), -1.0, 1.0);
      errors[i] = std::acos(cos_error) * 180 / std::numbers::pi;
      estimated[i] = -camera.WorldToCamera(ray.origin + hit.t * ray.direction).z();
      truth[i] = -true_depth(r, c);
    }
  std::vector<double> error, h_est, h_true, difference;
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (errors[i] < 0) continue;
    error.push_back(errors[i]);
    h_est.push_back(estimated[i]);
    h_true.push_back(truth[i]);
    difference.push_back(estimated[i] - truth[i]);
  }
  out.pixels = static_cast<std::int64_t>(error.size());
  if (error.empty()) return out;
  out.normal_error_median_deg = Percentile(error, 0.5);
  out.normal_error_p90_deg = Percentile(error, 0.9);
  for (double e : error) out.normal_error_mean_deg += e / static_cast<double>(error.size());
  const double offset = Percentile(difference, 0.5);
  for (double d : difference)
    out.height_rms += (d - offset) * (d - offset) / static_cast<double>(difference.size());
  out.height_rms = std::sqrt(out.height_rms);
  out.relief_truth = Percentile(h_true, 0.99) - Percentile(h_true, 0.01);
  out.relief_estimate = Percentile(h_est, 0.99) - Percentile(h_est, 0.01);
  out.relief_ratio = out.relief_truth > 0 ? out.relief_estimate / out.relief_truth : 0;
  return out;
}

}  // namespace semfield
