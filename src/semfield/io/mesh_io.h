#pragma once
// Triangle meshes in the formats specimen models and reconstructions come in: OBJ, STL
// (ASCII and binary) and PLY (ASCII and binary little-endian) are read; PLY (binary), OBJ
// and STL (binary, float32) are written. Polygons are split into triangle fans. STL's unindexed
// triangles are joined at bit-identical vertices so that the mesh's connectivity can be checked.
#include <filesystem>
#include <string>

#include "semfield/core/triangle_mesh.h"

namespace semfield {

// Format from the extension (.obj, .stl, .ply, any case). Every problem is an InputError
// naming the file: unknown extension, unreadable or truncated file, malformed lines or
// headers, vertex indices out of range, non-finite coordinates, no triangles.
TriangleMesh ReadMesh(const std::filesystem::path& path);

// .ply (binary little-endian, float64 vertices), .obj or .stl (binary, float32), written
// atomically.
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh);

// The checks ReadMesh applies, for meshes from elsewhere; `what` names the mesh in the
// message. Throws InputError.
void CheckMesh(const TriangleMesh& mesh, const std::string& what);

// Throws InputError if an edge is shared by more than two triangles (a non-manifold edge:
// inside and outside are undefined there) or a triangle repeats a vertex.
void RequireManifoldEdges(const TriangleMesh& mesh, const std::string& what);

}  // namespace semfield
