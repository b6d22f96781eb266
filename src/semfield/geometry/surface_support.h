#pragma once
// How well the views support each vertex of a surface (issue 38): which views see it first
// along their rays, and at what incidence. A vertex that no view sees within the BSE
// model's range (θ < 60°, SPEC §6) was not measured: the field there follows its priors
// (the solid prior under an overhang, the eikonal smoothness elsewhere), not the images.
// Geometric, so that any mesh of the same views (a reconstruction, a TSDF, a coarse mesh)
// is judged by one rule.
#include <cstdint>
#include <string_view>
#include <vector>

#include "semfield/core/camera.h"
#include "semfield/core/enum_names.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

// What a mesh file keeps of a surface (extract.keep): all of it, each vertex marked with its
// support, or only the triangles the views support (open where the field filled in space
// no view sees).
enum class SurfaceKeep { kAll, kSupported };
template <>
struct EnumNames<SurfaceKeep> {
  static constexpr std::string_view kWhat = "kept surface";
  static constexpr EnumName<SurfaceKeep> kNames[] = {{SurfaceKeep::kAll, "all"},
                                                     {SurfaceKeep::kSupported, "supported"}};
};

struct SupportOptions {
  double max_incidence_deg = 60;  // a view supports a vertex it sees first below this (SPEC §6)
  int min_views = 1;              // views that must support a vertex for it to count as supported

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

struct SurfaceSupport {
  // Per vertex: the views that see it first with incidence below max_incidence_deg
  // (the PLY property `support`); the smallest incidence, in degrees, among the views that
  // see it first at all (`incidence_deg`; −1 where none does); and support ≥ min_views.
  std::vector<int> views;
  std::vector<float> incidence_deg;
  std::vector<std::uint8_t> supported;
  std::vector<int> best_view;  // the camera of that smallest incidence; −1 where none sees it
  double supported_area = 0, unsupported_area = 0;  // by SupportedTriangles, mesh units²

  std::size_t SupportedVertices() const;
};

// `cameras` in the mesh's frame and units. A view sees a vertex first when the vertex
// projects inside its image, faces it (θ < 90°, by the area-weighted vertex normal) and its
// ray meets nothing more than half a median edge before the vertex.
SurfaceSupport ComputeSurfaceSupport(const TriangleMesh& mesh, const std::vector<Camera>& cameras,
                                     const SupportOptions& options = {});

// Per triangle: supported when at least two of its corners are.
std::vector<std::uint8_t> SupportedTriangles(const TriangleMesh& mesh,
                                             const SurfaceSupport& support);

// The support of a mesh's vertices picked by `vertex_map` (KeepTriangles'), its areas those
// of `mesh`, the mesh they were picked into.
SurfaceSupport PickVertices(const SurfaceSupport& support, const std::vector<int>& vertex_map,
                            const TriangleMesh& mesh);

}  // namespace semfield
