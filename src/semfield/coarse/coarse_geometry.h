#pragma once
// `semfield coarse`: coarse geometry from a dataset's own images, what the reference gets
// from commercial photogrammetry. Feature tracks give the depth
// range; plane-sweep stereo gives each view a depth map; the depth maps are fused (the TSDF
// of baseline/) into a mesh, which is rendered back into every view as the depth_map and
// conf_map that `semfield reconstruct` consumes; from its normals the BSE segments' azimuths
// are estimated unless the user gave them.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "semfield/baseline/tsdf_fusion.h"
#include "semfield/coarse/bundle_adjustment.h"
#include "semfield/coarse/features.h"
#include "semfield/coarse/segment_azimuths.h"
#include "semfield/coarse/stereo.h"
#include "semfield/core/triangle_mesh.h"
#include "semfield/io/dataset.h"

namespace semfield {

struct CoarseOptions {
  FeatureOptions features;
  bool refine_poses = true;  // bundle adjustment of the cameras against the tracks
  PoseRefinementOptions poses;
  StereoOptions stereo;
  TsdfOptions fusion;
  bool estimate_azimuths = true;  // when the dataset's are not user-given
  int azimuth_stride = 4;         // every 4th pixel of every view

  void Check() const;  // InputError naming the setting
};

struct CoarseViewReport {
  int index = 0;
  int keypoints = 0;
  std::vector<int> neighbours;  // dataset view indices (1-based)
  int planes = 0;
  double stereo_coverage = 0;  // fraction of pixels with stereo depth
  double coverage = 0;         // fraction with rendered coarse depth
};

struct CoarseReport {
  int tracks = 0;
  double track_rms_px = 0;  // reprojection error of the kept tracks
  int matched_pairs = 0, pairs = 0;
  std::optional<PoseRefinement> poses;  // when refined
  std::vector<CoarseViewReport> views;
  int stereo_downsample = 1;  // the factor the stereo worked at
  std::int64_t mesh_triangles = 0;
  std::optional<AzimuthEstimate> azimuths;
  double seconds_features = 0, seconds_stereo = 0, seconds_fusion = 0, seconds_azimuths = 0;
};

// Stage names and fractions done, for progress reports.
using CoarseProgress = std::function<void(const std::string& stage, double fraction)>;

// Fills every view's depth and confidence (replacing any), refines its camera (unless
// refine_poses is off, or the tracks are too few), and sets the manifest's azimuths when
// estimated. InputError when the images give too little to work with (no tracks, no depth).
CoarseReport BuildCoarseGeometry(Dataset& dataset, const CoarseOptions& options,
                                 TriangleMesh* mesh = nullptr, const CoarseProgress& progress = {});

}  // namespace semfield
