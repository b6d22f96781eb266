#include "semfield/mesh/mesh_ops.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/Geometry>

namespace semfield {

double SurfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) area += TriangleArea(mesh, t);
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
  std::vector<std::uint8_t> marked(mesh.triangles.size());
  for (std::size_t i = 0; i < marked.size(); ++i) marked[i] = keep[labels[i]];
  return KeepTriangles(mesh, marked);
}

TriangleMesh KeepTriangles(const TriangleMesh& mesh, const std::vector<std::uint8_t>& keep,
                           std::vector<int>* vertex_map) {
  if (keep.size() != mesh.triangles.size())
    throw std::invalid_argument("KeepTriangles: one flag per triangle expected");
  TriangleMesh out;
  std::vector<int> new_index(mesh.vertices.size(), -1);
  if (vertex_map) vertex_map->clear();
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (!keep[i]) continue;
    Eigen::Vector3i t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k) {
      int& v = new_index[t[k]];
      if (v < 0) {
        v = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[t[k]]);
        if (vertex_map) vertex_map->push_back(t[k]);
      }
      t[k] = v;
    }
    out.triangles.push_back(t);
  }
  return out;
}

TriangleMesh ClusterVertices(const TriangleMesh& mesh, double cell) {
  if (!(cell > 0)) throw std::invalid_argument("ClusterVertices: cell must be > 0");
  TriangleMesh out;
  if (mesh.vertices.empty()) return out;
  Eigen::AlignedBox3d bounds;
  for (const Eigen::Vector3d& v : mesh.vertices) bounds.extend(v);
  // Cell coordinates packed into one key: 21 bits each covers a 2-million-cell side.
  auto key = [&](const Eigen::Vector3d& v) {
    const Eigen::Vector3d c = ((v - bounds.min()) / cell).array().floor();
    return (static_cast<std::uint64_t>(c.x()) << 42) | (static_cast<std::uint64_t>(c.y()) << 21) |
           static_cast<std::uint64_t>(c.z());
  };
  if ((bounds.sizes() / cell).maxCoeff() >= (1 << 21))
    throw std::invalid_argument("ClusterVertices: cell too small for the mesh's extent");
  std::unordered_map<std::uint64_t, int> cluster_of_key;
  std::vector<int> cluster(mesh.vertices.size());
  std::vector<int> members;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const auto [it, added] =
        cluster_of_key.try_emplace(key(mesh.vertices[v]), static_cast<int>(out.vertices.size()));
    if (added) {
      out.vertices.emplace_back(Eigen::Vector3d::Zero());
      members.push_back(0);
    }
    cluster[v] = it->second;
    out.vertices[it->second] += mesh.vertices[v];
    ++members[it->second];
  }
  for (std::size_t c = 0; c < out.vertices.size(); ++c) out.vertices[c] /= members[c];
  std::unordered_set<std::uint64_t> seen;  // a triangle by its sorted corners
  std::vector<bool> used(out.vertices.size(), false);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3i m(cluster[t[0]], cluster[t[1]], cluster[t[2]]);
    if (m[0] == m[1] || m[1] == m[2] || m[0] == m[2]) continue;
    std::array<std::uint64_t, 3> s{static_cast<std::uint64_t>(m[0]),
                                   static_cast<std::uint64_t>(m[1]),
                                   static_cast<std::uint64_t>(m[2])};
    std::sort(s.begin(), s.end());
    if (!seen.insert((s[0] << 42) | (s[1] << 21) | s[2]).second) continue;
    out.triangles.push_back(m);
    used[m[0]] = used[m[1]] = used[m[2]] = true;
  }
  // Only the vertices the triangles use.
  std::vector<int> index(out.vertices.size(), -1);
  std::vector<Eigen::Vector3d> kept;
  for (std::size_t c = 0; c < out.vertices.size(); ++c) {
    if (!used[c]) continue;
    index[c] = static_cast<int>(kept.size());
    kept.push_back(out.vertices[c]);
  }
  for (Eigen::Vector3i& t : out.triangles) t = {index[t[0]], index[t[1]], index[t[2]]};
  out.vertices = std::move(kept);
  return out;
}

TriangleMesh SimplifyForDisplay(const TriangleMesh& mesh, std::size_t max_triangles) {
  if (mesh.triangles.size() <= max_triangles) return mesh;
  // Start from the mean edge length, at which clustering keeps most triangles.
  double edge = 0;
  for (const Eigen::Vector3i& t : mesh.triangles)
    edge += (mesh.vertices[t[1]] - mesh.vertices[t[0]]).norm();
  double cell = edge / mesh.triangles.size();
  for (;;) {
    TriangleMesh coarse = ClusterVertices(mesh, cell);
    if (coarse.triangles.size() <= max_triangles) return coarse;
    cell *= std::pow(2.0, 0.25);
  }
}

}  // namespace semfield
