#pragma once
// Small geometric utilities on triangle meshes.
#include "semfield/core/scene_box.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

double SurfaceArea(const TriangleMesh& mesh);
// Signed volume by the divergence theorem: positive for a closed, outward-oriented mesh.
double SignedVolume(const TriangleMesh& mesh);
// Applies x → x·scale + offset to every vertex.
void TransformVertices(TriangleMesh& mesh, double scale, const Eigen::Vector3d& offset);
// Bounding box of the vertices (lo = hi = 0 for an empty mesh).
SceneBox Bounds(const TriangleMesh& mesh);

}  // namespace semfield
