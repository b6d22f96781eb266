#pragma once
// The options `semfield import`, `run` and `baseline` share, as parsed, and what they become.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "semfield/acquisition/import.h"
#include "semfield/baseline/photometric_stereo.h"
#include "semfield/coarse/coarse_geometry.h"

namespace semfield::cli {

struct ImportArgs {
  std::string views_csv, detector, projection = "orthographic", specimen_class, name, colmap,
                                   metashape, tilt;
  std::vector<double> azimuths;
  std::optional<int> crop_bottom;  // unset: from the metadata
  bool pixel_units = false;
};

// The options of the files' reading (views.csv, detector, azimuths, projection, data bar,
// calibrated cameras, tilts); not the folder, output, or coarse depth.
void AddImportOptions(CLI::App* cmd, ImportArgs& args);
ImportOptions ToImportOptions(const ImportArgs& args);  // InputError naming the setting
void LogImport(const ImportSummary& summary, const std::string& output);

// The options of the coarse geometry (stereo, pose refinement).
void AddCoarseOptions(CLI::App* cmd, CoarseOptions& options);

// The options of single-view photometric stereo (`baseline photometric`, and `run` on one
// view); `calibration`: a bse_parameters.json.
void AddPhotometricOptions(CLI::App* cmd, PhotometricStereoOptions& options,
                           std::filesystem::path& calibration);

}  // namespace semfield::cli
