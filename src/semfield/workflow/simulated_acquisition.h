#pragma once
// `semfield simulate` as one call: a dataset with ground truth (SPEC §9, docs/simulator.md)
// from a procedural specimen or a mesh file, and, if asked, the same acquisition as a
// microscope's TIFFs (OUT/tiff), so that import, coarse and run have files with truth.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "semfield/acquisition/vendor_tiffs.h"
#include "semfield/sim/simulate.h"
#include "semfield/sim/specimens.h"

namespace semfield {

struct SimulatedAcquisitionOptions {
  // The specimen: a procedural one, or a mesh file in `mesh_unit` (nm, um, mm, m) times
  // `mesh_scale`, placed on the substrate. Exactly one of them.
  std::optional<ProceduralSpecimen> specimen;
  SpecimenOptions specimen_options;  // seed: the simulation's
  std::filesystem::path mesh;
  std::string mesh_unit = "um";
  double mesh_scale = 1.0;
  // The manifest's class; unset: the procedural specimen's, or other for a mesh.
  std::optional<SpecimenClass> specimen_class;
  SimulationOptions simulation;  // its name and class are set from the specimen
  // Also write the acquisition as this vendor's TIFFs into OUT/tiff (needs the stage plan of
  // a single-axis stage: simulation.stage.single_axis, no explicit views).
  std::optional<VendorTiffOptions> tiff;
  // Also write it as 8-bit exports of this format without metadata, and their views.csv, into
  // OUT/export (the same stage plan).
  std::optional<ImageFormat> export_format;
  bool overwrite = false;  // the output folder contract of docs/reliability.md

  void Check() const;  // InputError naming the setting
};

struct SimulatedAcquisitionSummary {
  std::string name;  // the specimen's
  std::size_t specimen_triangles = 0;
  SimulationSummary simulation;
  std::optional<std::filesystem::path> tiffs;    // OUT/tiff, when written
  std::optional<std::filesystem::path> exports;  // OUT/export, when written
  double seconds = 0;

  std::string BriefReport() const;
};

// Views as a list "x:-10,y:5,none:0" (AXIS:DEGREES, AXIS x, y or none); InputError naming
// the setting `views` otherwise.
std::vector<ViewTilt> ParseViewTilts(const std::string& text);

// µm per unit of a mesh file ("nm", "um", "mm", "m"); InputError naming mesh_unit otherwise.
double MicrometresPerUnit(const std::string& unit);

// Called after each view is rendered: (views done, views in all).
SimulatedAcquisitionSummary SimulateAcquisition(const SimulatedAcquisitionOptions& options,
                                                const std::filesystem::path& output,
                                                const SimulationProgress& progress = {});

}  // namespace semfield
