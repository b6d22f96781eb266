#include "semfield/mesh/mesh_ops.h"

#include <Eigen/Geometry>

namespace semfield {

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    area += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
  }
  return area;
}

double SignedVolume(const TriangleMesh& mesh) {
  double volume = 0;
  for (const Eigen::Vector3i& t : mesh.triangles)
    volume += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]])) / 6.0;
  return volume;
}

void TransformVertices(TriangleMesh& mesh, double scale, const Eigen::Vector3d& offset) {
  for (Eigen::Vector3d& v : mesh.vertices) v = v * scale + offset;
}

}  // namespace semfield
