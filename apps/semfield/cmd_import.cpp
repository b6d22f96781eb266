// `semfield import TIFF_DIR -o DATASET`: a microscope's TIFFs to a dataset with cameras
// (docs/import.md).
#include <spdlog/spdlog.h>

#include "commands.h"
#include "import_args.h"
#include "semfield/acquisition/import.h"
#include "semfield/workflow/coarse_mesh.h"
#include "semfield/workflow/simulated_acquisition.h"

namespace semfield::cli {

ImportOptions ToImportOptions(const ImportArgs& args) {
  ImportOptions options;
  if (!args.tilt.empty()) SetTilts(args.tilt, options);
  if (!args.detector.empty()) options.detector = ParseEnum<DetectorType>(args.detector);
  options.projection = ParseEnum<Projection>(args.projection);
  options.segment_azimuths_deg = args.azimuths;
  options.crop_bottom = args.crop_bottom;
  options.pixel_units = args.pixel_units;
  if (!args.views_csv.empty()) options.views_csv = args.views_csv;
  if (!args.specimen_class.empty())
    options.specimen = ParseEnum<SpecimenClass>(args.specimen_class);
  options.name = args.name;
  if (!args.colmap.empty()) options.colmap_model = args.colmap;
  if (!args.metashape.empty()) options.metashape_cameras = args.metashape;
  return options;
}

void LogImport(const ImportSummary& summary, const std::string& output) {
  spdlog::info("read {}", summary.BriefReport());
  for (const std::string& assumption : summary.assumptions) spdlog::warn("assumed: {}", assumption);
  spdlog::info("wrote {} ({}; see import_report.json)", output,
               summary.coarse_depth ? "cameras and coarse depth: ready for reconstruct"
                                    : "cameras only: coarse geometry comes next");
}

void AddImportOptions(CLI::App* cmd, ImportArgs& args) {
  cmd->add_option("--views", args.views_csv, "views.csv (default: FOLDER/views.csv if present)");
  cmd->add_option("--detector", args.detector, "4Q or 3Q (default: 4Q if a Q4 image exists)");
  cmd->add_option("--azimuths", args.azimuths, "Segment azimuths, degrees (default: SPEC §1)");
  cmd->add_option("--projection", args.projection, "orthographic, or pinhole (f = WD / pixel)")
      ->capture_default_str();
  cmd->add_option("--crop-bottom", args.crop_bottom,
                  "Rows of data bar to crop (default: from the metadata)");
  cmd->add_flag("--pixel-units", args.pixel_units,
                "No pixel size needed: lengths in pixels of the images (px), whatever the "
                "metadata says; no output is in µm");
  cmd->add_option("--specimen-class", args.specimen_class, "TPL, pollen, SiC or other");
  cmd->add_option("--name", args.name, "Dataset name (default: the folder's)");
  cmd->add_option("--colmap", args.colmap,
                  "COLMAP text model (cameras.txt, images.txt) of these files: its cameras "
                  "replace the nominal ones");
  cmd->add_option("--metashape", args.metashape,
                  "Agisoft Metashape camera export (XML) of these files: its cameras replace the "
                  "nominal ones");
  cmd->add_option("--tilt", args.tilt,
                  "Stage tilts of the views in file-name order, FIRST:STEP:LAST or a comma list "
                  "(degrees), over the metadata (views.csv's tilt_deg wins); or 'estimate': "
                  "those no file records, from the images (a series in ascending order)");
}

namespace {

struct ImportCommandArgs {
  std::string folder, output, coarse_mesh, mesh_unit = "um", metashape_depth;
  bool overwrite = false;
  ImportArgs import;
};

int RunImport(const ImportCommandArgs& args) {
  ImportOptions options = ToImportOptions(args.import);
  options.overwrite = args.overwrite;
  if (!args.metashape_depth.empty()) options.metashape_depth = args.metashape_depth;
  if (!args.coarse_mesh.empty())
    options.coarse_depth =
        CoarseDepthFromMesh(args.coarse_mesh, MicrometresPerUnit(args.mesh_unit));
  LogImport(ImportAcquisition(args.folder, options, args.output), args.output);
  return 0;
}

}  // namespace

Command AddImportCommand(CLI::App& app) {
  auto args = std::make_shared<ImportCommandArgs>();
  CLI::App* cmd = app.add_subcommand("import",
                                     "A microscope's TIFFs (ZEISS, Thermo Fisher/FEI, TESCAN, "
                                     "Hitachi, JEOL) to a dataset with cameras");
  cmd->add_option("folder", args->folder, "Folder of .tif files (and views.csv)")->required();
  cmd->add_option("-o,--output", args->output, "Dataset folder to write")->required();
  cmd->add_flag("--overwrite", args->overwrite,
                "Replace what another command or the user left in the folder");
  AddImportOptions(cmd, args->import);
  cmd->add_option("--metashape-depth", args->metashape_depth,
                  "Folder of the depth maps Metashape exported for those cameras (32-bit float "
                  "TIFF, CAMERA.tif): the views' coarse depth");
  cmd->add_option("--coarse-mesh", args->coarse_mesh,
                  "Coarse geometry as a mesh (.ply, .obj, .stl) in the dataset's frame: its "
                  "depth and confidence are rendered into every view");
  cmd->add_option("--mesh-unit", args->mesh_unit, "Unit of the mesh: nm, um, mm, m")
      ->capture_default_str();
  return {cmd, [args] { return RunImport(*args); }};
}

}  // namespace semfield::cli
