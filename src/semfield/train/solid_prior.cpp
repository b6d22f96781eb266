#include "semfield/train/solid_prior.h"

#include <cmath>

#include "semfield/core/counter_random.h"
#include "semfield/core/error.h"
#include "semfield/train/training_views.h"

namespace semfield {

void SolidPriorOptions::Check(std::string_view prefix) const {
  if (points < 0 || points > 1000000)
    ThrowSettingError(prefix, "points", "must be in [0, 1000000]");
  if (!(margin >= 0 && margin <= 100)) ThrowSettingError(prefix, "margin", "must be in [0, 100]");
  if (min_views < 1 || min_views > 100000)
    ThrowSettingError(prefix, "min_views", "must be in [1, 100000]");
  if (!(weight >= 0 && weight <= 1e6)) ThrowSettingError(prefix, "weight", "must be in [0, 1e6]");
}

bool BehindEveryView(const TrainingScene& scene, const Eigen::Vector3d& x,
                     const SolidPriorOptions& options) {
  const Eigen::Vector3d world = scene.frame.ToScene(x);
  int behind = 0;
  for (const TrainingView& view : scene.views) {
    const Eigen::Vector3d uvz = view.camera->Project(world);
    const double u = std::floor(uvz.x()), v = std::floor(uvz.y());
    if (!(u >= 0 && v >= 0 && u < scene.width && v < scene.height && uvz.z() > 0)) continue;
    const float depth = view.depth(static_cast<int>(v), static_cast<int>(u));
    if (!std::isfinite(depth)) return false;
    const double distance =
        uvz.z() * view.camera->RayDistancePerDepth(uvz.x(), uvz.y()) * scene.frame.scale;
    if (distance < depth + options.margin) return false;
    ++behind;
  }
  return behind >= options.min_views;
}

std::vector<float> DrawSolidPoints(const TrainingScene& scene, const SolidPriorOptions& options,
                                   std::uint64_t seed) {
  const SceneBox& box = scene.training_box;
  // Every step, a projection into each view per point: in parallel, gathered in draw order.
  std::vector<Eigen::Vector3d> drawn(options.points);
  std::vector<std::uint8_t> solid(options.points);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < options.points; ++k) {
    for (int a = 0; a < 3; ++a)
      drawn[k][a] = box.lo[a] + counter_random::Uniform(counter_random::Hash(seed, k, a)) *
                                    (box.hi[a] - box.lo[a]);
    solid[k] = BehindEveryView(scene, drawn[k], options);
  }
  std::vector<float> points;
  for (int k = 0; k < options.points; ++k)
    if (solid[k])
      for (int a = 0; a < 3; ++a) points.push_back(static_cast<float>(drawn[k][a]));
  return points;
}

double SolidPriorLoss(const float* sdf, std::size_t n, double weight, float* d_sdf) {
  if (n == 0) return 0;
  double loss = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(sdf[i] > 0)) continue;
    loss += sdf[i];
    d_sdf[i] += static_cast<float>(weight / n);
  }
  return loss / n;
}

}  // namespace semfield
