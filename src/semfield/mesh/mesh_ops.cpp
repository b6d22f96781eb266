#include "semfield/mesh/mesh_ops.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>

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

std::vector<int> TriangleComponents(const TriangleMesh& mesh, int* count) {
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int k = 1; k < 3; ++k) parent[root(t[k])] = root(t[0]);
  std::vector<int> label_of_root(mesh.vertices.size(), -1), labels(mesh.triangles.size());
  int next = 0;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    int& label = label_of_root[root(mesh.triangles[i][0])];
    if (label < 0) label = next++;
    labels[i] = label;
  }
  if (count) *count = next;
  return labels;
}

TriangleMesh KeepComponents(const TriangleMesh& mesh, const std::vector<int>& triangles, int* kept,
                            int* total) {
  int count = 0;
  const std::vector<int> labels = TriangleComponents(mesh, &count);
  std::vector<char> keep(count, 0);
  for (int t : triangles) {
    if (t < 0 || t >= static_cast<int>(labels.size()))
      throw std::out_of_range("KeepComponents: triangle index out of range");
    keep[labels[t]] = 1;
  }
  if (kept) *kept = static_cast<int>(std::count(keep.begin(), keep.end(), 1));
  if (total) *total = count;
  TriangleMesh out;
  std::vector<int> new_index(mesh.vertices.size(), -1);
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (!keep[labels[i]]) continue;
    Eigen::Vector3i t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k) {
      int& v = new_index[t[k]];
      if (v < 0) {
        v = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[t[k]]);
      }
      t[k] = v;
    }
    out.triangles.push_back(t);
  }
  return out;
}

}  // namespace semfield
