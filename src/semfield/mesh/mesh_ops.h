#pragma once
// Small geometric utilities on triangle meshes.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/triangle_mesh.h"

namespace semfield {

double SurfaceArea(const TriangleMesh& mesh);
// Signed volume by the divergence theorem: positive for a closed, outward-oriented mesh.
double SignedVolume(const TriangleMesh& mesh);
// Applies x → x·scale + offset to every vertex.
void TransformVertices(TriangleMesh& mesh, double scale, const Eigen::Vector3d& offset);

// Connected components of the triangles (joined where they share a vertex): a label per
// triangle, 0 … count − 1 in order of first appearance.
std::vector<int> TriangleComponents(const TriangleMesh& mesh, int* count = nullptr);
// The components that contain at least one of `triangles`, with only the vertices they use;
// `kept` and `total` (optional) receive the number of components kept and in all.
TriangleMesh KeepComponents(const TriangleMesh& mesh, const std::vector<int>& triangles,
                            int* kept = nullptr, int* total = nullptr);
// The triangles that `keep` (one per triangle) marks, with only the vertices they use, in
// their order; `vertex_map` (if given) receives, per vertex of the result, its index in `mesh`.
TriangleMesh KeepTriangles(const TriangleMesh& mesh, const std::vector<std::uint8_t>& keep,
                           std::vector<int>* vertex_map = nullptr);

// Vertex clustering (Rossignac and Borrel): the vertices inside each cube of side `cell` of a
// grid merged into their mean, triangles that collapse dropped, as are repeats of a triangle.
// Coarsens a mesh for display fast and keeps its shape to within a cell; the result need not
// be manifold. std::invalid_argument unless cell > 0.
TriangleMesh ClusterVertices(const TriangleMesh& mesh, double cell);
// ClusterVertices with the finest cell (growing by 2^(1/4)) that leaves at most
// `max_triangles`; the mesh itself if it has no more than that.
TriangleMesh SimplifyForDisplay(const TriangleMesh& mesh, std::size_t max_triangles);

}  // namespace semfield
