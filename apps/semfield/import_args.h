#pragma once
// The settings `semfield import` and `semfield run` share, as parsed, and what they become.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "semfield/acquisition/import.h"

namespace semfield::cli {

struct ImportArgs {
  std::string folder, output, views_csv, detector, projection = "orthographic", specimen_class;
  std::vector<double> azimuths;
  int crop_bottom = -1;
  std::string name;
  std::string coarse_mesh, mesh_unit = "um", colmap, metashape, metashape_depth, tilt;
  bool overwrite = false;
};

// The options of the TIFFs' reading (views.csv, detector, azimuths, projection, data bar,
// calibrated cameras, tilts); not the folder, output, or coarse depth.
void AddImportOptions(CLI::App* cmd, ImportArgs& args);
// InputError naming the setting for a bad value.
ImportOptions ToImportOptions(const ImportArgs& args);
void LogImport(const ImportSummary& summary, const std::string& output);

}  // namespace semfield::cli
