#pragma once
// Triangle meshes in the formats specimen models and reconstructions come in: OBJ, STL
// (ASCII and binary) and PLY (ASCII and binary little-endian) are read; PLY (binary), OBJ
// and STL (binary, float32) are written. Polygons are split into triangle fans. STL's unindexed
// triangles are joined at bit-identical vertices so that the mesh's connectivity can be checked.
#include <filesystem>
#include <string>
#include <vector>

#include "semfield/core/triangle_mesh.h"

namespace semfield {

// A per-vertex scalar (the reconstruction's `support`, `incidence_deg`, ...): a float32
// vertex property of PLY files, which MeshLab and CloudCompare show as scalar fields.
struct VertexProperty {
  std::string name;
  std::vector<float> values;  // one per vertex
};

// Format from the extension (.obj, .stl, .ply, any case). Every problem is an InputError
// naming the file: unknown extension, unreadable or truncated file, malformed lines or
// headers, vertex indices out of range, non-finite coordinates, no triangles.
// `properties` (if given) receives a PLY file's scalar vertex properties other than x, y, z.
TriangleMesh ReadMesh(const std::filesystem::path& path,
                      std::vector<VertexProperty>* properties = nullptr);

// .ply (binary little-endian, float64 vertices, then `properties` as float32), .obj or .stl
// (binary, float32; they have no place for properties), written atomically.
// std::invalid_argument for a property without a value per vertex or a one-word name.
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh,
               const std::vector<VertexProperty>& properties = {});

// The checks ReadMesh applies, for meshes from elsewhere; `what` names the mesh in the
// message. Throws InputError.
void CheckMesh(const TriangleMesh& mesh, const std::string& what);

// Throws InputError if an edge is shared by more than two triangles (a non-manifold edge:
// inside and outside are undefined there) or a triangle repeats a vertex.
void RequireManifoldEdges(const TriangleMesh& mesh, const std::string& what);

}  // namespace semfield
