#pragma once
// A dataset in the layout of the published NFH-SEM data (SPEC §2):
//   camera/001.npz … NNN.npz   intrinsic_mat (3×3), extrinsic_mat (3×4 world-to-camera),
//                              depth_map (H×W z-depth of the coarse geometry, NaN = none),
//                              conf_map (H×W, 0..1)
//   Q1/001.png … Q4/NNN.png    8-bit grey BSE segment images (no Q4 for 3Q)
//   SE/NNN.png                 optional secondary-electron images
//   scene.yaml                 optional manifest (semfield's addition)
// A view whose npz exists but whose Q1 image does not is a depth-only ("virtual") view. A
// dataset without any Q folder but with SE images is an SE-only acquisition (semfield's
// addition: a tilt series of the secondary-electron detector alone, the one most labs take).
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "semfield/core/camera.h"
#include "semfield/core/image.h"
#include "semfield/core/scene_box.h"
#include "semfield/io/manifest.h"

namespace semfield {

struct View {
  int index = 0;  // 1-based, the NNN of the file names
  Camera camera;
  FloatImage depth;                 // z-depth of the coarse geometry, NaN where there is none
  FloatImage confidence;            // 0..1, same size as depth
  std::vector<ByteImage> segments;  // Q1..QK as stored; empty for a depth-only view
  std::optional<ByteImage> se;

  bool HasBse() const { return !segments.empty(); }
  bool HasImages() const { return HasBse() || se.has_value(); }
  // False for a view with cameras only (camera/NNN.npz without depth_map and conf_map, as
  // `semfield import` writes them before coarse geometry): depth and confidence are empty.
  bool HasDepth() const { return depth.size() > 0; }
};

struct Dataset {
  std::filesystem::path root;
  Manifest manifest;
  std::vector<View> views;  // views[i].index == i + 1

  int SegmentCount() const { return semfield::SegmentCount(manifest.detector); }
  bool HasBse() const {  // some view has BSE segment images (false: an SE-only acquisition)
    for (const View& v : views)
      if (v.HasBse()) return true;
    return false;
  }
  bool HasCoarseDepth() const {  // some view has coarse depth
    for (const View& v : views)
      if (v.HasDepth()) return true;
    return false;
  }
  std::vector<Camera> Cameras() const {  // of the views, in their order
    std::vector<Camera> cameras;
    for (const View& v : views) cameras.push_back(v.camera);
    return cameras;
  }
  int Width() const { return views.empty() ? 0 : views.front().camera.width(); }
  int Height() const { return views.empty() ? 0 : views.front().camera.height(); }
};

// Reads and validates everything (SPEC §2: every file is untrusted). Any problem is an
// InputError naming the file: missing folders (no Q folder and no SE folder), numbering gaps,
// truncated or corrupt npz, arrays of the wrong dtype/shape, non-finite matrices, all-NaN
// depth, confidence outside [0, 1], images whose size differs from the depth map's, missing
// segment images.
Dataset ReadDataset(const std::filesystem::path& root);

// Writes the layout above (and scene.yaml), each file atomically. Reading the result gives
// back the same arrays bit for bit.
void WriteDataset(const Dataset& dataset, const std::filesystem::path& root);

// What WriteDataset writes into a dataset folder, relative to it: scene.yaml, camera, Q1…Q4
// and SE (the layout above), for the commands that record their outputs (OutputFolder).
std::vector<std::string> DatasetEntries();

// A simulated dataset's truth folder (SPEC §9; the manifest's `truth`), named once: what the
// simulator writes and the evaluation, the report and profiles read.
class TruthFolder {
 public:
  explicit TruthFolder(std::filesystem::path path) : path_(std::move(path)) {}
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path mesh() const { return path_ / "mesh.ply"; }  // with the substrate
  std::filesystem::path visible_mesh() const { return path_ / "visible_mesh.ply"; }
  std::filesystem::path coarse_mesh() const { return path_ / "coarse_mesh.ply"; }
  std::filesystem::path bse_parameters() const { return path_ / "bse_parameters.json"; }
  std::filesystem::path simulation_record() const { return path_ / "simulation.json"; }
  std::filesystem::path view_maps(int view) const;  // NNN.npz of the 1-based view

 private:
  std::filesystem::path path_;
};

// The truth folder of the dataset at `root`, or nullopt when its manifest names none (not a
// simulated dataset).
std::optional<TruthFolder> TruthOf(const std::filesystem::path& root, const Manifest& manifest);
// The truth folder of the dataset folder `dataset`, which must be a simulated one, and its
// manifest. InputError naming the file for a folder that is no dataset or names no truth.
std::pair<TruthFolder, Manifest> RequireTruth(const std::filesystem::path& dataset);

// Name of view `index`'s files without extension: "001" (wider past 999 views).
std::string ViewFileStem(int index);

// SPEC §2 depth conversion: z-depth → distance along the pixel-centre ray, NaN kept NaN.
FloatImage RayDistanceDepth(const Camera& camera, const FloatImage& z_depth);

// Scene box of SPEC §3: the manifest's override if present, else from the coarse depth.
SceneBox DatasetSceneBox(const Dataset& dataset, const SceneBoxOptions& options = {});

}  // namespace semfield
