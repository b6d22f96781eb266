#pragma once
// Which points of a surface the views see: what a reconstruction from those views can
// recover, and so what the truth side of the metrics should count.
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/camera.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

class RayCaster;

class SeenByViews {
 public:
  // `mesh` is the whole surface, hidden parts included: it is both what the points lie on
  // and what occludes them.
  SeenByViews(const TriangleMesh& mesh, std::vector<Camera> views);
  ~SeenByViews();
  SeenByViews(const SeenByViews&) = delete;
  SeenByViews& operator=(const SeenByViews&) = delete;

  // True if, for some view, `point` projects inside the image and the ray of that pixel meets
  // the mesh no earlier than at `point`. Thread-safe.
  bool operator()(const Eigen::Vector3d& point) const;

 private:
  std::unique_ptr<RayCaster> caster_;
  std::vector<Camera> views_;
  double back_off_;   // orthographic rays start this far in front of the point
  double tolerance_;  // an occluder must lie this much before the point
};

}  // namespace semfield
