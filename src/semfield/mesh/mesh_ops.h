#pragma once
// Small geometric utilities on triangle meshes.
#include <Eigen/Core>

#include "semfield/core/triangle_mesh.h"

namespace semfield {

double SurfaceArea(const TriangleMesh& mesh);
// Signed volume by the divergence theorem: positive for a closed, outward-oriented mesh.
double SignedVolume(const TriangleMesh& mesh);
// Applies x → x·scale + offset to every vertex.
void TransformVertices(TriangleMesh& mesh, double scale, const Eigen::Vector3d& offset);

}  // namespace semfield
