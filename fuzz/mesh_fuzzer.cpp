// Feeds arbitrary bytes to the mesh readers (PLY, OBJ, STL; the first byte picks the
// format, the rest is the file): a mesh that passes CheckMesh, or an InputError.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_support.h"
#include "semfield/core/error.h"
#include "semfield/io/mesh_io.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".ply", ".obj", ".stl"};
  const auto path = semfield::fuzz::Scratch() / (std::string("mesh") + kExtensions[data[0] % 3]);
  semfield::fuzz::WriteBytes(path, std::span(data + 1, size - 1));
  try {
    const semfield::TriangleMesh mesh = semfield::ReadMesh(path);
    semfield::CheckMesh(mesh, "fuzz");
    semfield::RequireManifoldEdges(mesh, "fuzz");
  } catch (const semfield::InputError&) {
  }
  return 0;
}
