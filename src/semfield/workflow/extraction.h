#pragma once
// `semfield extract` as one call: a reconstruction's surface again from the newest complete
// checkpoint of its result folder, at another resolution or only inside a region, without
// training: mesh.ply and mesh.obj (scene units), mesh_um.{ply,obj,stl} (µm) in a folder of
// their own.
#include <filesystem>
#include <optional>
#include <string>

#include "semfield/core/scene_box.h"

namespace semfield {

struct ExtractAgainOptions {
  int resolution = 0;  // fine grid samples along the longest axis; 0: the run's
  // Only inside this box: µm, or scene units where the dataset gives no um_per_unit; none:
  // the whole scene box.
  std::optional<SceneBox> region;
  // Empty: the result's extract_N (N the resolution). Not the result itself, its dataset, or
  // a folder inside either that their next run replaces.
  std::filesystem::path output;
  bool overwrite = false;  // meshes in `output` that no extract wrote (docs/reliability.md)

  void Check() const;  // InputError naming the setting
};

struct ExtractAgainSummary {
  std::filesystem::path output;
  int resolution = 0, step = 0;  // the grid used, the checkpoint's step
  std::size_t triangles = 0;
  int components_kept = 0, components = 0;

  std::string BriefReport() const;
};

// InputError naming the file or setting: a result ResultFolder::Open refuses, one without
// config.yaml or a complete checkpoint, a region outside the scene box.
ExtractAgainSummary ExtractAgain(const std::filesystem::path& result,
                                 const ExtractAgainOptions& options);

}  // namespace semfield
