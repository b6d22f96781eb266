#include "semfield/core/scene_box.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "semfield/core/error.h"

namespace semfield {

std::optional<std::pair<double, double>> SceneBox::Intersect(const Ray& ray, double t_min) const {
  double t0 = t_min;
  double t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double d = ray.direction[a];
    const double o = ray.origin[a];
    if (d == 0.0) {
      if (o < lo[a] || o > hi[a]) return std::nullopt;
      continue;
    }
    double ta = (lo[a] - o) / d;
    double tb = (hi[a] - o) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return std::nullopt;
  }
  return std::make_pair(t0, t1);
}

void SceneBox::Check() const {
  if (!lo.allFinite() || !hi.allFinite()) ThrowSettingError("scene_box", "must be finite");
  if (!((hi - lo).array() > 0).all())
    ThrowSettingError("scene_box", "upper corner must exceed the lower one on every axis");
}

void SceneBoxOptions::Check(std::string_view prefix) const {
  if (!(lower_quantile >= 0 && lower_quantile < 1))
    ThrowSettingError(prefix, "lower_quantile", "must be in [0, 1)");
  if (!(upper_quantile > lower_quantile && upper_quantile <= 1))
    ThrowSettingError(prefix, "upper_quantile", "must be in (lower_quantile, 1]");
  if (!(margin >= 0 && margin <= 10)) ThrowSettingError(prefix, "margin", "must be in [0, 10]");
  if (max_points_per_view <= 0)
    ThrowSettingError(prefix, "max_points_per_view", "must be positive");
  if (!(common_view_fraction >= 0 && common_view_fraction <= 1))
    ThrowSettingError(prefix, "common_view_fraction", "must be in [0, 1]");
}

SceneBox SceneBoxFromPoints(std::vector<Eigen::Vector3d> points, const SceneBoxOptions& options) {
  options.Check();
  if (points.empty()) throw InputError("scene box: no valid coarse-depth points to bound");
  SceneBox box;
  std::vector<double> axis(points.size());
  for (int a = 0; a < 3; ++a) {
    for (size_t i = 0; i < points.size(); ++i) axis[i] = points[i][a];
    auto at = [&](double q) {
      const size_t k = static_cast<size_t>(std::llround(q * (axis.size() - 1)));
      std::nth_element(axis.begin(), axis.begin() + k, axis.end());
      return axis[k];
    };
    box.lo[a] = at(options.lower_quantile);
    box.hi[a] = at(options.upper_quantile);
  }
  // A flat specimen still needs thickness: pad by the largest extent, never by zero.
  const double extent = (box.hi - box.lo).maxCoeff();
  if (!(extent > 0)) throw InputError("scene box: the coarse-depth points are all one point");
  const double pad = options.margin * extent;
  box.lo.array() -= pad;
  box.hi.array() += pad;
  for (int a = 0; a < 3; ++a) {
    const double thin = 0.05 * extent;  // keep every axis at least 5 % of the largest
    if (box.hi[a] - box.lo[a] < thin) {
      const double mid = 0.5 * (box.hi[a] + box.lo[a]);
      box.lo[a] = mid - 0.5 * thin;
      box.hi[a] = mid + 0.5 * thin;
    }
  }
  return options.cube ? box.Cube() : box;
}

namespace {

// Whether at least `fraction` of the views hold p (world) inside their image, in front of
// the camera: the views' common field.
bool InCommonField(std::span<const DepthView> views, const Eigen::Vector3d& p, double fraction) {
  const double needed = std::ceil(fraction * views.size() - 1e-9);
  int inside = 0;
  for (const DepthView& view : views) {
    const Eigen::Vector3d uvz = view.camera->Project(p);
    inside += uvz.z() > 0 && uvz.x() >= 0 && uvz.y() >= 0 && uvz.x() <= view.camera->width() &&
              uvz.y() <= view.camera->height();
  }
  return inside >= needed;
}

}  // namespace

SceneBox SceneBoxFromDepth(std::span<const DepthView> views, const SceneBoxOptions& options) {
  options.Check();
  std::vector<Eigen::Vector3d> points;
  for (const DepthView& view : views) {
    const FloatImage& z = *view.z_depth;
    const Eigen::Index n = z.size();
    const Eigen::Index stride = std::max<Eigen::Index>(1, n / options.max_points_per_view);
    for (Eigen::Index i = 0; i < n; i += stride) {
      const float d = z.data()[i];
      if (!std::isfinite(d) || d <= 0) continue;
      const int row = static_cast<int>(i / z.cols());
      const int col = static_cast<int>(i % z.cols());
      points.push_back(view.camera->BackProject(col + 0.5, row + 0.5, d));
    }
  }
  if (options.common_view_fraction > 0) {
    // Each point projected into every view: labelled in parallel, gathered in order.
    std::vector<std::uint8_t> in_common(points.size());
#pragma omp parallel for schedule(static)
    for (std::int64_t k = 0; k < static_cast<std::int64_t>(points.size()); ++k)
      in_common[k] = InCommonField(views, points[k], options.common_view_fraction);
    std::vector<Eigen::Vector3d> common;
    for (std::size_t k = 0; k < points.size(); ++k)
      if (in_common[k]) common.push_back(points[k]);
    // Views that share no region (not a tilt series about one centre): bound them all.
    if (!common.empty()) points = std::move(common);
  }
  return SceneBoxFromPoints(std::move(points), options);
}

TrainingFrame TrainingFrame::For(const SceneBox& box, double half_extent) {
  box.Check();
  return {box.Centre(), half_extent / box.HalfExtent().maxCoeff()};
}

}  // namespace semfield
