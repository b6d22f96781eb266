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

// The area of triangle t of `mesh`.
double TriangleArea(const TriangleMesh& mesh, const Eigen::Vector3i& t);

// Area-weighted vertex normals: unit, zero for a vertex no triangle with area uses.
std::vector<Eigen::Vector3d> VertexNormals(const TriangleMesh& mesh);

// Adds the closed, outward-oriented box [lo, hi] (8 corners, 12 triangles): corner c has bit
// 1 set for +x, 2 for +y, 4 for +z.
void AppendBox(TriangleMesh& mesh, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

// Both meshes in one (b's triangles re-indexed after a's vertices).
inline TriangleMesh Joined(TriangleMesh a, const TriangleMesh& b) {
  const int base = static_cast<int>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Eigen::Vector3i& t : b.triangles)
    a.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  return a;
}

}  // namespace semfield
