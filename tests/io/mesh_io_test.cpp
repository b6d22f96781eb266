#include "semfield/io/mesh_io.h"

#include <cstring>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

using testing::Slurp;

TriangleMesh Tetrahedron() {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string ErrorOf(const std::filesystem::path& path) {
  try {
    ReadMesh(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MeshIo, PlyAndObjRoundTrip) {
  testing::TempDir dir;
  TriangleMesh mesh = Tetrahedron();
  mesh.vertices[3] = {0.1234567890123, -2.5, 1e-7};
  for (const char* name : {"t.ply", "t.obj"}) {
    WriteMesh(dir / name, mesh);
    const TriangleMesh back = ReadMesh(dir / name);
    ASSERT_EQ(back.vertices.size(), 4u);
    ASSERT_EQ(back.triangles, mesh.triangles);
    for (int v = 0; v < 4; ++v)
      EXPECT_TRUE(back.vertices[v].isApprox(mesh.vertices[v], 1e-8)) << name;
  }
  EXPECT_EQ(ReadMesh(dir / "t.ply").vertices[3], mesh.vertices[3]);  // binary: exact
}

// Vertex properties (the reconstruction's support) travel in PLY files as float32 columns
// after x, y, z and read back by name; readers that want only the geometry skip them.
TEST(MeshIo, PlyVertexPropertiesRoundTrip) {
  testing::TempDir dir;
  const TriangleMesh mesh = Tetrahedron();
  const std::vector<VertexProperty> properties{{"support", {0, 3, 37, 1}},
                                               {"incidence_deg", {-1, 12.5f, 59.75f, 0}}};
  WriteMesh(dir / "t.ply", mesh, properties);
  std::vector<VertexProperty> back;
  const TriangleMesh geometry = ReadMesh(dir / "t.ply", &back);
  EXPECT_EQ(geometry.vertices, mesh.vertices);
  EXPECT_EQ(geometry.triangles, mesh.triangles);
  ASSERT_EQ(back.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(back[k].name, properties[k].name);
    EXPECT_EQ(back[k].values, properties[k].values);
  }
  EXPECT_EQ(ReadMesh(dir / "t.ply").vertices, mesh.vertices);
  EXPECT_NE(Slurp(dir / "t.ply").find("property float incidence_deg\n"), std::string::npos);
  // OBJ and STL have no place for them: written without.
  WriteMesh(dir / "t.obj", mesh, properties);
  EXPECT_EQ(ReadMesh(dir / "t.obj", &back).triangles, mesh.triangles);
  EXPECT_TRUE(back.empty());
  EXPECT_THROW(WriteMesh(dir / "t.ply", mesh, {{"support", {1, 2}}}), std::invalid_argument);
  EXPECT_THROW(WriteMesh(dir / "t.ply", mesh, {{"two words", {1, 2, 3, 4}}}),
               std::invalid_argument);
}

// STL keeps float32 corners and each triangle's own copies of them: reading joins the copies
// again, and the normals written point outward (the right-hand rule of the corners).
TEST(MeshIo, StlRoundTripKeepsTrianglesAndOutwardNormals) {
  testing::TempDir dir;
  const TriangleMesh mesh = Tetrahedron();
  WriteMesh(dir / "t.stl", mesh);
  EXPECT_EQ(std::filesystem::file_size(dir / "t.stl"), 84u + 4 * 50);
  const TriangleMesh back = ReadMesh(dir / "t.stl");
  ASSERT_EQ(back.vertices.size(), 4u);
  ASSERT_EQ(back.triangles.size(), 4u);
  for (std::size_t t = 0; t < 4; ++t)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(back.vertices[back.triangles[t][k]], mesh.vertices[mesh.triangles[t][k]]);
  std::ifstream in(dir / "t.stl", std::ios::binary);
  in.seekg(84);
  float normal[3];
  in.read(reinterpret_cast<char*>(normal), sizeof normal);  // of {0, 2, 1}: the face z = 0
  EXPECT_EQ(normal[0], 0.0f);
  EXPECT_EQ(normal[1], 0.0f);
  EXPECT_EQ(normal[2], -1.0f);
  EXPECT_THROW(WriteMesh(dir / "t.off", mesh), InputError);
}

TEST(MeshIo, ReadsAsciiPlyWithExtraPropertiesAndQuads) {
  testing::TempDir dir;
  WriteText(dir / "q.ply",
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n"
            "0 0 0 255\n1 0 0 0\n1 1 0 0\n0 1 0 0\n4 0 1 2 3\n");
  const TriangleMesh mesh = ReadMesh(dir / "q.ply");
  EXPECT_EQ(mesh.vertices.size(), 4u);
  EXPECT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(mesh.vertices[2], Eigen::Vector3d(1, 1, 0));
}

// Element counts beyond what the file can hold (found by the mesh fuzzer: an element of no
// properties and 66 trillion items looped for minutes) are cheap: skipped when there is
// nothing to read, refused otherwise.
TEST(MeshIo, PlyElementCountsAreBoundedByTheFile) {
  testing::TempDir dir;
  const std::string body =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\n";
  WriteText(dir / "empty_element.ply", "ply\nformat ascii 1.0\nelement note 66666666666666\n" +
                                           body + "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(ReadMesh(dir / "empty_element.ply").triangles.size(), 1u);
  WriteText(dir / "huge.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 66666666666666\n"
            "property float x\nproperty float y\nproperty float z\nend_header\n");
  try {
    ReadMesh(dir / "huge.ply");
    FAIL() << "a huge element count was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("more than the file holds"), std::string::npos)
        << e.what();
  }
}

TEST(MeshIo, ReadsObjCornersAndNegativeIndices) {
  testing::TempDir dir;
  WriteText(dir / "a.obj",
            "# c\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf -3 -2 -1\n");
  const TriangleMesh mesh = ReadMesh(dir / "a.obj");
  ASSERT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(mesh.triangles[1], Eigen::Vector3i(0, 1, 2));
}

TEST(MeshIo, ReadsBinaryAndAsciiStlJoiningVertices) {
  testing::TempDir dir;
  const TriangleMesh tetra = Tetrahedron();
  std::string binary(80, ' ');
  const std::uint32_t count = 4;
  binary.append(reinterpret_cast<const char*>(&count), 4);
  std::string ascii = "solid t\n";
  for (const Eigen::Vector3i& t : tetra.triangles) {
    float record[12] = {0};
    ascii += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k) {
      for (int a = 0; a < 3; ++a)
        record[3 + 3 * k + a] = static_cast<float>(tetra.vertices[t[k]][a]);
      ascii += "vertex " + std::to_string(tetra.vertices[t[k]].x()) + " " +
               std::to_string(tetra.vertices[t[k]].y()) + " " +
               std::to_string(tetra.vertices[t[k]].z()) + "\n";
    }
    ascii += "endloop\nendfacet\n";
    binary.append(reinterpret_cast<const char*>(record), 48);
    binary.append(2, '\0');
  }
  ascii += "endsolid t\n";
  WriteText(dir / "b.stl", binary);
  WriteText(dir / "a.stl", ascii);
  for (const char* name : {"b.stl", "a.stl"}) {
    const TriangleMesh mesh = ReadMesh(dir / name);
    EXPECT_EQ(mesh.vertices.size(), 4u) << name;
    EXPECT_EQ(mesh.triangles.size(), 4u) << name;
    EXPECT_NO_THROW(RequireManifoldEdges(mesh, name));
  }
}

TEST(MeshIo, BadMeshesGetClearErrors) {
  testing::TempDir dir;
  WriteText(dir / "empty.obj", "");
  EXPECT_NE(ErrorOf(dir / "empty.obj").find("no triangles"), std::string::npos);
  WriteText(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_NE(ErrorOf(dir / "nan.obj").find("non-finite"), std::string::npos)
      << ErrorOf(dir / "nan.obj");
  WriteText(dir / "index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  EXPECT_NE(ErrorOf(dir / "index.obj").find("refers to vertex"), std::string::npos);
  WriteText(dir / "garbage.obj", "v 0 0\n");
  EXPECT_NE(ErrorOf(dir / "garbage.obj").find("line 1"), std::string::npos);
  WriteText(dir / "short.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
            "property float x\nproperty float y\nproperty float z\nend_header\n\x01");
  EXPECT_NE(ErrorOf(dir / "short.ply").find("truncated"), std::string::npos)
      << ErrorOf(dir / "short.ply");
  WriteText(dir / "x.3ds", "");
  EXPECT_NE(ErrorOf(dir / "x.3ds").find("valid: .obj, .stl, .ply"), std::string::npos);
  EXPECT_NE(ErrorOf(dir / "missing.ply").find("missing.ply"), std::string::npos);
  // Every message names the file.
  EXPECT_NE(ErrorOf(dir / "nan.obj").find("nan.obj"), std::string::npos);

  // Three triangles on one edge: inside and outside are undefined there.
  TriangleMesh fin = Tetrahedron();
  fin.vertices.emplace_back(1, 1, 1);
  fin.triangles.emplace_back(0, 1, 4);
  try {
    RequireManifoldEdges(fin, "fin.obj");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("non-manifold edge"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("fin.obj"), std::string::npos);
  }
}

}  // namespace
}  // namespace semfield
