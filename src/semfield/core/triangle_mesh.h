#pragma once
// An indexed triangle mesh: the ground-truth specimen, the coarse geometry and the
// reconstruction all use this one type.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace semfield {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside

  bool Empty() const { return triangles.empty(); }
};

}  // namespace semfield
