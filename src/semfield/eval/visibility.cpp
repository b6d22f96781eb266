#include "semfield/eval/visibility.h"

#include "semfield/geometry/ray_caster.h"

namespace semfield {

SeenByViews::SeenByViews(const TriangleMesh& mesh, std::vector<Camera> views)
    : caster_(std::make_unique<RayCaster>(mesh, /*substrate=*/false)), views_(std::move(views)) {
  const double diagonal = caster_->MeshBounds().diagonal().norm();
  back_off_ = 2 * diagonal + 1;
  // Well above Embree's single-precision error at the back-off distance, well below a pixel.
  tolerance_ = 1e-5 * back_off_;
}

SeenByViews::~SeenByViews() = default;

bool SeenByViews::operator()(const Eigen::Vector3d& point) const {
  for (const Camera& view : views_) {
    const Eigen::Vector3d uvz = view.Project(point);
    if (!(uvz.x() >= 0 && uvz.x() < view.width() && uvz.y() >= 0 && uvz.y() < view.height()))
      continue;
    Ray ray;
    double distance;
    if (view.projection() == Projection::kPinhole) {
      if (!(uvz.z() > 0)) continue;
      ray.origin = view.Centre();
      distance = (point - ray.origin).norm();
      ray.direction = (point - ray.origin) / distance;
    } else {
      // The SEM's parallel projection sees from infinitely far: anything in front occludes.
      ray.direction = view.ViewDirection();
      ray.origin = point - back_off_ * ray.direction;
      distance = back_off_;
    }
    const RayHit hit = caster_->Intersect(ray, 0.0, distance - tolerance_);
    if (!hit.Hit() || hit.t >= distance - tolerance_) return true;
  }
  return false;
}

}  // namespace semfield
