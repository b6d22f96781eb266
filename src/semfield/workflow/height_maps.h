#pragma once
// `semfield heightmap` as one call: a view's height map of a result's mesh (the top view by
// default) as Gwyddion Simple Field (.gsf, metres), 32-bit float TIFF (µm, pixel size in
// its resolution tags) and a colour picture with colour and scale bars (docs/outputs.md).
#include <filesystem>
#include <string>

#include "semfield/pipeline/result_folder.h"

namespace semfield {

struct HeightMapOptions {
  int view = 0;                            // 1-based; 0: the view looking most nearly straight down
  std::string mesh = ResultFolder::kMesh;  // inside the result, scene units
  std::filesystem::path output;            // folder; empty: the result's heightmaps/

  void Check() const;  // InputError naming the setting
};

struct HeightMapSummary {
  int view = 0;  // 1-based
  int width = 0, height = 0;
  double pixel_um = 0;
  int missing = 0;          // pixels without surface
  std::string unit = "µm";  // of heights and pixel: LengthUnit of the dataset (µm, px, ...)
  std::filesystem::path gsf, tiff, picture;

  std::string BriefReport() const;
};

// InputError naming the setting or file: a view the dataset lacks, a missing mesh.
HeightMapSummary WriteHeightMaps(const ResultFolder& result, const HeightMapOptions& options);

}  // namespace semfield
