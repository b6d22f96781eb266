#include "semfield/workflow/simulated_acquisition.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "semfield/core/error.h"
#include "semfield/core/stopwatch.h"
#include "semfield/io/dataset.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/output_folder.h"

namespace semfield {

namespace fs = std::filesystem;

std::vector<ViewTilt> ParseViewTilts(const std::string& text) {
  std::vector<ViewTilt> views;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) {
    const size_t colon = item.find(':');
    if (colon == std::string::npos)
      ThrowSettingError("views", "'" + item + "' is not AXIS:DEGREES (AXIS: x, y or none)");
    const std::string axis = item.substr(0, colon);
    ViewTilt view;
    view.axis = axis == "x" ? TiltAxis::kX : axis == "y" ? TiltAxis::kY : TiltAxis::kNone;
    if (axis != "x" && axis != "y" && axis != "none")
      ThrowSettingError("views", "unknown axis '" + axis + "' (valid: x, y, none)");
    try {
      view.tilt_deg = std::stod(item.substr(colon + 1));
    } catch (const std::exception&) {
      ThrowSettingError("views", "'" + item + "': the tilt is not a number");
    }
    views.push_back(view);
  }
  return views;
}

double MicrometresPerUnit(const std::string& unit) {
  if (unit == "nm") return 1e-3;
  if (unit == "um") return 1.0;
  if (unit == "mm") return 1e3;
  if (unit == "m") return 1e6;
  ThrowSettingError("mesh_unit", "unknown unit '" + unit + "' (valid: nm, um, mm, m)");
}

void SimulatedAcquisitionOptions::Check() const {
  if (specimen.has_value() == !mesh.empty())
    throw InputError(
        "give exactly one specimen: a procedural one (specimen) or a mesh file (mesh)");
  if (!mesh.empty()) {
    MicrometresPerUnit(mesh_unit);
    if (!(mesh_scale > 0 && std::isfinite(mesh_scale)))
      ThrowSettingError("mesh_scale", "must be a positive number");
  }
  simulation.Check();
  if (tiff) tiff->Check();
  // A microscope's files record a stage that tilts about one axis (x) and rotates: explicit
  // views about x (or untilted), or the stage plan of a single-axis stage.
  const bool single_axis =
      simulation.views.empty()
          ? simulation.stage.single_axis
          : std::all_of(simulation.views.begin(), simulation.views.end(),
                        [](const ViewTilt& v) { return v.axis != TiltAxis::kY; });
  for (const auto& [asked, setting] :
       {std::pair{tiff.has_value(), "tiff"}, std::pair{export_format.has_value(), "export"}})
    if (asked && !single_axis)
      ThrowSettingError(setting,
                        "a microscope's files need a single-axis stage: single_axis_stage, or "
                        "explicit views about x (x:-5,x:5) or untilted (none:0)");
}

std::string SimulatedAcquisitionSummary::BriefReport() const {
  const SimulationSummary& s = simulation;
  return fmt::format(
      "{} views at {:.4g} µm/px; coarse geometry {} triangles; {:.1f} s (scene {:.1f}, coarse "
      "{:.1f}, views {:.1f}, writing {:.1f}){}",
      s.views, s.pixel_size_um, s.coarse_triangles, seconds, s.seconds_scene, s.seconds_coarse,
      s.seconds_views, s.seconds_writing,
      (tiffs ? "; the acquisition as TIFFs in " + tiffs->string() : std::string()) +
          (exports ? "; as exports in " + exports->string() : std::string()));
}

SimulatedAcquisitionSummary SimulateAcquisition(const SimulatedAcquisitionOptions& options,
                                                const fs::path& output,
                                                const SimulationProgress& progress) {
  options.Check();
  SimulationOptions simulation = options.simulation;
  TriangleMesh specimen;
  if (!options.mesh.empty()) {
    const double um = MicrometresPerUnit(options.mesh_unit) * options.mesh_scale;
    specimen = PlaceOnSubstrate(ReadMesh(options.mesh), um, options.mesh.string());
    simulation.name = options.mesh.stem().string();
    simulation.specimen_class = SpecimenClass::kOther;
  } else {
    SpecimenOptions specimen_options = options.specimen_options;
    specimen_options.seed = simulation.seed;
    specimen = MakeSpecimen(*options.specimen, specimen_options);
    simulation.name = std::string(ToString(*options.specimen));
    simulation.specimen_class = ClassOf(*options.specimen);
  }
  if (options.specimen_class) simulation.specimen_class = *options.specimen_class;
  SimulatedAcquisitionSummary summary;
  summary.name = simulation.name;
  summary.specimen_triangles = specimen.triangles.size();
  spdlog::info("specimen '{}': {} triangles", simulation.name, specimen.triangles.size());

  std::vector<std::string> outputs = DatasetEntries();
  outputs.insert(outputs.end(), {"truth", "tiff", "export"});
  OutputFolder folder(output, "simulate");
  const fs::path staging = folder.StartStaged(outputs, options.overwrite);
  const Stopwatch clock;
  summary.simulation = Simulate(specimen, simulation, staging, progress);
  summary.seconds = clock.Seconds();
  if (options.tiff) {
    VendorTiffOptions tiff = *options.tiff;
    tiff.pixel_size_um = summary.simulation.pixel_size_um;
    WriteVendorTiffs(ReadDataset(staging), tiff, staging / "tiff");
    summary.tiffs = output / "tiff";
  }
  if (options.export_format) {
    VendorTiffOptions exported;
    exported.pixel_size_um = summary.simulation.pixel_size_um;
    exported.export_format = options.export_format;
    WriteVendorTiffs(ReadDataset(staging), exported, staging / "export");
    summary.exports = output / "export";
  }
  folder.Commit();
  return summary;
}

}  // namespace semfield
