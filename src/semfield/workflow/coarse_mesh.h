#pragma once
// Coarse geometry given as a mesh (`semfield import --coarse-mesh`): its depth and
// confidence rendered into every view of the imported dataset.
#include <filesystem>
#include <functional>

#include "semfield/io/dataset.h"

namespace semfield {

// What ImportOptions::coarse_depth calls: the mesh (in the dataset's frame, `um_per_unit` µm
// per unit of the file) rendered into each view. The mesh is read now (InputError naming
// the file); a view that does not see it is an InputError naming both.
std::function<void(Dataset&)> CoarseDepthFromMesh(const std::filesystem::path& mesh,
                                                  double um_per_unit);

}  // namespace semfield
