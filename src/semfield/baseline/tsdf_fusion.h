#pragma once
// Baseline "coarse geometry alone" of SPEC §11: the dataset's per-view coarse depth maps
// fused into a truncated signed distance volume (projective TSDF, as in KinectFusion) and
// meshed at its zero level set. What the neural reconstruction starts from, without the BSE
// images.
//
// Sparse: only 8³-voxel blocks (OpenVDB leaves) within the truncation band of some
// back-projected depth sample are fused. Each voxel averages, over the views it projects
// into, the projective signed distance (measured z-depth minus the voxel's, converted to
// distance along the ray), truncated at +τ in free space and weighted by the depth's
// confidence; a view in which the voxel lies more than τ behind the measured surface is
// occluded there and ignored. A voxel that no view sees from the front or within the band
// is unknown (deep inside, or where no depth map reaches), and no triangle is made next to
// an unknown voxel: the surface is only where the band's two signs meet, and the mesh ends
// where the depth maps end instead of closing off against nothing.
#include <cstdint>
#include <span>
#include <string_view>

#include "semfield/core/camera.h"
#include "semfield/core/image.h"
#include "semfield/core/scene_box.h"
#include "semfield/core/triangle_mesh.h"
#include "semfield/io/dataset.h"

namespace semfield {

struct TsdfOptions {
  // Edge of a voxel, scene units. 0: automatic, max(longest side of the scene box / 512,
  // mean pixel footprint at the box centre): 512 samples per side are the SPEC §8
  // extraction grid the reconstruction is meshed on, so both are compared at the same
  // resolution; and a depth map holds no detail finer than its pixels.
  double voxel_size = 0;
  // Half-width τ of the truncation band, in voxels. Must exceed the spread of the depth maps
  // between views (their disagreement on the same surface), else surfaces tear.
  double truncation = 4;
  // At most this many voxels along the box's longest side (memory: a dense block mask).
  int max_voxels_per_side = 4096;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

struct TsdfView {
  const Camera* camera = nullptr;
  const FloatImage* z_depth = nullptr;     // z-depth, NaN = no depth
  const FloatImage* confidence = nullptr;  // 0..1, same size; nullptr: confidence 1
};

struct TsdfStats {
  double voxel_size = 0;                             // used, scene units
  double truncation_distance = 0;                    // τ, scene units
  Eigen::Vector3i voxels = Eigen::Vector3i::Zero();  // grid size over the scene box
  std::int64_t active_blocks = 0;                    // 8³ blocks fused
  std::int64_t known_voxels = 0;                     // voxels at least one view sees
  std::int64_t dropped_triangles = 0;                // next to unknown voxels
  double seconds_activation = 0, seconds_fusion = 0, seconds_meshing = 0;
};

// Voxel size of TsdfOptions::voxel_size = 0 for these views and box.
double AutomaticVoxelSize(std::span<const TsdfView> views, const SceneBox& box);

// The zero level set of the fused volume inside `box`, scene units, triangles
// counter-clockwise seen from outside (the free space the cameras look through). Views are
// processed in parallel; the result does not depend on the number of threads. Empty if the
// depth maps give no surface inside the box.
TriangleMesh FuseDepthMaps(std::span<const TsdfView> views, const SceneBox& box,
                           const TsdfOptions& options, TsdfStats* stats = nullptr);

// Every view of the dataset (depth-only views too) over DatasetSceneBox(dataset).
TriangleMesh FuseDatasetDepth(const Dataset& dataset, const TsdfOptions& options,
                              TsdfStats* stats = nullptr);

}  // namespace semfield
