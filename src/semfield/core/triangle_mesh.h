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

// Both meshes in one (b's triangles re-indexed after a's vertices).
inline TriangleMesh Joined(TriangleMesh a, const TriangleMesh& b) {
  const int base = static_cast<int>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Eigen::Vector3i& t : b.triangles)
    a.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  return a;
}

}  // namespace semfield
