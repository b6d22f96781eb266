#include "semfield/workflow/coarse_mesh.h"

#include "semfield/core/error.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/io/mesh_io.h"
#include "semfield/sim/simulated_coarse.h"

namespace semfield {

std::function<void(Dataset&)> CoarseDepthFromMesh(const std::filesystem::path& path,
                                                  double um_per_unit) {
  TriangleMesh mesh = ReadMesh(path);
  for (Eigen::Vector3d& v : mesh.vertices) v *= um_per_unit;
  return [mesh = std::move(mesh), path](Dataset& dataset) {
    const RayCaster caster(mesh, false);
    for (View& view : dataset.views) {
      CoarseDepth depth = RenderCoarseDepth(caster, view.camera);
      if (!(depth.depth.array() == depth.depth.array()).any())
        ThrowFileError(path, "view " + ViewFileStem(view.index) +
                                 " does not see the mesh (it must lie in the dataset's frame: "
                                 "µm, origin at the eucentric point, z up)");
      view.depth = std::move(depth.depth);
      view.confidence = std::move(depth.confidence);
    }
  };
}

}  // namespace semfield
