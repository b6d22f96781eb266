#pragma once
// The simulator's coarse initial geometry (SPEC §9), its stand-in for multi-view stereo (the
// coarse geometry semfield makes from images is coarse/coarse_geometry.h):
// the true solid blurred by a level-set Gaussian (a voxel occupancy convolved with a
// Gaussian and cut at 1/2, which rounds edges and fills narrow gaps as stereo does),
// displaced by a smooth random 3D vector field, with optional holes; rendered to each
// view's depth_map with a conf_map.
#include <cstdint>
#include <string_view>

#include <Eigen/Geometry>

#include "semfield/core/camera.h"
#include "semfield/core/image.h"
#include "semfield/core/triangle_mesh.h"
#include "semfield/geometry/ray_caster.h"

namespace semfield {

struct SimulatedCoarseOptions {
  double voxel_um = 0.4;              // grid spacing of the occupancy
  double blur_um = 1.2;               // σ of the level-set Gaussian
  double noise_amplitude_um = 0.5;    // RMS displacement per axis
  double noise_wavelength_um = 10.0;  // typical wavelength of the displacement field
  int holes = 0;                      // holes cut into the specimen's part of the surface
  double hole_radius_um = 3.0;
  // Further holes until at least this fraction of the specimen part's area is cut away.
  double hole_fraction = 0;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

// Builds the coarse surface of `truth` (closed parts; with its substrate, everything below
// z = 0 is solid) inside `region` (scene units). `specimen` bounds where holes may go.
TriangleMesh SimulateCoarseGeometry(const RayCaster& truth, const Eigen::AlignedBox3d& region,
                                    const Eigen::AlignedBox3d& specimen,
                                    const SimulatedCoarseOptions& options, std::uint64_t seed);

struct CoarseDepth {
  FloatImage depth;       // z-depth, NaN where the coarse surface is missing
  FloatImage confidence;  // |cos| between the coarse normal and the ray, 0 where missing
};
CoarseDepth RenderCoarseDepth(const RayCaster& coarse, const Camera& camera);

}  // namespace semfield
