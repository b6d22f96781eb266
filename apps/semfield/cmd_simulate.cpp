// `semfield simulate`: an SEM dataset with ground truth from a procedural specimen or a
// mesh file (SPEC §9).
#include <chrono>
#include <filesystem>
#include <optional>
#include <sstream>

#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/acquisition/vendor_tiffs.h"
#include "semfield/core/error.h"
#include "semfield/io/dataset.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/output_folder.h"
#include "semfield/sim/simulate.h"
#include "semfield/sim/specimens.h"

namespace semfield::cli {
namespace {

struct SimulateArgs {
  std::string specimen;
  std::string mesh;
  std::string mesh_unit = "um";
  double mesh_scale = 1.0;
  std::string output;
  bool overwrite = false;
  std::string projection = "orthographic";
  std::string detector = "4Q";
  std::vector<double> azimuths;
  std::vector<int> size{1024, 768};
  std::string views;
  std::string specimen_class;
  std::string tiff;  // vendor of the TIFFs to write too
  int tiff_bits = 16;
  SpecimenOptions specimen_options;
  SimulationOptions options;
};

// "x:-10,y:5,none:0" → the view list.
std::vector<ViewTilt> ParseViews(const std::string& text) {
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

int RunSimulate(SimulateArgs& args) {
  SimulationOptions options = args.options;
  if (args.size.size() != 2) ThrowSettingError("size", "needs WIDTH HEIGHT");
  options.width = args.size[0];
  options.height = args.size[1];
  options.projection = ParseEnum<Projection>(args.projection);
  options.detector_type = ParseEnum<DetectorType>(args.detector);
  options.detector.segment_azimuths_deg =
      args.azimuths.empty() ? DefaultSegmentAzimuthsDeg(options.detector_type) : args.azimuths;
  if (!args.views.empty()) options.views = ParseViews(args.views);

  TriangleMesh specimen;
  if (!args.mesh.empty()) {
    const double um = MicrometresPerUnit(args.mesh_unit) * args.mesh_scale;
    specimen = PlaceOnSubstrate(ReadMesh(args.mesh), um, args.mesh);
    options.name = std::filesystem::path(args.mesh).stem().string();
    options.specimen_class = SpecimenClass::kOther;
  } else {
    const ProceduralSpecimen kind = ParseEnum<ProceduralSpecimen>(args.specimen);
    specimen = MakeSpecimen(kind, args.specimen_options);
    options.name = std::string(ToString(kind));
    options.specimen_class = ClassOf(kind);
  }
  if (!args.specimen_class.empty())
    options.specimen_class = ParseEnum<SpecimenClass>(args.specimen_class);
  spdlog::info("specimen '{}': {} triangles", options.name, specimen.triangles.size());

  options.Check();
  std::optional<VendorTiffOptions> tiff;
  if (!args.tiff.empty()) {
    tiff.emplace();
    tiff->vendor = ParseEnum<Vendor>(args.tiff);
    tiff->bits = args.tiff_bits;
    if (!options.views.empty() || !options.stage.single_axis)
      ThrowSettingError("tiff",
                        "vendor TIFFs need the stage plan of a single-axis stage: add "
                        "--single-axis-stage (and no --views)");
  }
  OutputFolder folder(args.output, "simulate");
  folder.StartFresh({"scene.yaml", "camera", "Q1", "Q2", "Q3", "Q4", "SE", "truth", "tiff"},
                    args.overwrite);
  const auto start = std::chrono::steady_clock::now();
  const SimulationSummary summary =
      Simulate(specimen, options, args.output,
               [](int done, int total) { spdlog::info("view {}/{} rendered", done, total); });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  spdlog::info(
      "wrote {}: {} views of {}x{} px at {:.4g} µm/px; coarse geometry {} triangles; {:.1f} s "
      "(scene {:.1f}, coarse {:.1f}, views {:.1f}, writing {:.1f})",
      args.output, summary.views, options.width, options.height, summary.pixel_size_um,
      summary.coarse_triangles, seconds, summary.seconds_scene, summary.seconds_coarse,
      summary.seconds_views, summary.seconds_writing);
  if (tiff) {
    tiff->pixel_size_um = summary.pixel_size_um;
    WriteVendorTiffs(ReadDataset(args.output), *tiff, std::filesystem::path(args.output) / "tiff");
    spdlog::info("wrote the acquisition as {} TIFFs into {}/tiff", args.tiff, args.output);
  }
  return 0;
}

}  // namespace

double MicrometresPerUnit(const std::string& unit) {
  if (unit == "nm") return 1e-3;
  if (unit == "um") return 1.0;
  if (unit == "mm") return 1e3;
  if (unit == "m") return 1e6;
  ThrowSettingError("mesh-unit", "unknown unit '" + unit + "' (valid: nm, um, mm, m)");
}

Command AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd =
      app.add_subcommand("simulate", "Simulate an SEM dataset with ground truth (SPEC §9)");
  SimulationOptions& o = args->options;
  auto* source = cmd->add_option("--specimen", args->specimen,
                                 "Procedural specimen: terrace, woodpile, pollen, sic");
  cmd->add_option("--mesh", args->mesh, "Specimen mesh file (.obj, .stl, .ply)")->excludes(source);
  cmd->add_option("--mesh-unit", args->mesh_unit, "Unit of the mesh file: nm, um, mm, m")
      ->capture_default_str();
  cmd->add_option("--mesh-scale", args->mesh_scale, "Extra scale applied to the mesh")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output, "Output dataset folder")->required();
  cmd->add_flag("--overwrite", args->overwrite,
                "Replace what another command or the user left in the folder");
  cmd->add_option("--size", args->size, "Image WIDTH HEIGHT (pixels)")
      ->expected(2)
      ->capture_default_str();
  cmd->add_option("--projection", args->projection, "orthographic or pinhole")
      ->capture_default_str();
  cmd->add_option("--pixel-size", o.pixel_size_um, "µm per pixel (0: fit the specimen)")
      ->capture_default_str();
  cmd->add_option("--pinhole-distance", o.pinhole_distance_widths,
                  "Pinhole camera distance, in image widths")
      ->capture_default_str();
  cmd->add_option("--tilt-min", o.stage.tilt_min_deg, "Lowest stage tilt, degrees")
      ->capture_default_str();
  cmd->add_option("--tilt-max", o.stage.tilt_max_deg, "Highest stage tilt, degrees")
      ->capture_default_str();
  cmd->add_flag("--single-axis-stage", o.stage.single_axis,
                "Second series on a stage with one tilt axis: rotated 90°, then tilted about x");
  cmd->add_option("--tiff", args->tiff,
                  "Also write the acquisition as a microscope's TIFFs into OUT/tiff: zeiss, fei, "
                  "tescan, hitachi or jeol (needs --single-axis-stage)");
  cmd->add_option("--tiff-bits", args->tiff_bits, "Bits per sample of those TIFFs: 8 or 16")
      ->capture_default_str();
  cmd->add_option("--tilt-step", o.stage.tilt_step_deg, "Stage tilt step, degrees")
      ->capture_default_str();
  cmd->add_option("--views", args->views,
                  "Explicit views instead of the tilt plan: x:-10,y:5,none:0");
  cmd->add_option("--detector", args->detector, "BSE detector layout: 4Q or 3Q")
      ->capture_default_str();
  cmd->add_option("--azimuths", args->azimuths, "Segment azimuths, degrees (default: SPEC §1)");
  cmd->add_option("--inner-radius", o.detector.inner_radius_mm, "Detector inner radius, mm")
      ->capture_default_str();
  cmd->add_option("--outer-radius", o.detector.outer_radius_mm, "Detector outer radius, mm")
      ->capture_default_str();
  cmd->add_option("--detector-below", o.detector.below_pole_piece_mm,
                  "Detector plane below the pole piece, mm")
      ->capture_default_str();
  cmd->add_option("--working-distance", o.detector.working_distance_mm, "Working distance, mm")
      ->capture_default_str();
  cmd->add_option("--segment-gap", o.detector.gap_deg, "Gap between segments, degrees")
      ->capture_default_str();
  cmd->add_option("--shadow-rays", o.shadow_rays_per_segment, "Shadow rays per segment and pixel")
      ->capture_default_str();
  cmd->add_flag("--shadow-early-out", o.shadow_early_out,
                "Skip a segment's other shadow rays when its 16 probes are all clear (faster, "
                "slightly biased toward no shadow)");
  cmd->add_option("--bse-noise", o.bse_noise_sigma, "BSE noise σ, intensity units (0..1)")
      ->capture_default_str();
  cmd->add_option("--bse-brightest", o.bse.brightest, "Brightest shadow-free BSE intensity")
      ->capture_default_str();
  cmd->add_flag("!--no-se", o.se_images, "Do not write SE images");
  cmd->add_option("--se-noise", o.se.noise_sigma, "SE noise σ, intensity units")
      ->capture_default_str();
  cmd->add_option("--se-side", o.se.side_gain, "Weight of the side-detector term in SE images")
      ->capture_default_str();
  cmd->add_option("--coarse-voxel", o.coarse.voxel_um, "Coarse geometry voxel, µm")
      ->capture_default_str();
  cmd->add_option("--coarse-blur", o.coarse.blur_um, "Coarse geometry blur σ, µm")
      ->capture_default_str();
  cmd->add_option("--coarse-noise", o.coarse.noise_amplitude_um,
                  "Coarse geometry displacement RMS per axis, µm")
      ->capture_default_str();
  cmd->add_option("--coarse-wavelength", o.coarse.noise_wavelength_um,
                  "Coarse geometry displacement wavelength, µm")
      ->capture_default_str();
  cmd->add_option("--coarse-holes", o.coarse.holes, "Holes in the coarse geometry")
      ->capture_default_str();
  cmd->add_option("--coarse-hole-fraction", o.coarse.hole_fraction,
                  "More holes until this fraction of the specimen's coarse surface is cut away")
      ->capture_default_str();
  cmd->add_option("--coarse-hole-radius", o.coarse.hole_radius_um, "Hole radius, µm")
      ->capture_default_str();
  cmd->add_flag("!--no-substrate", o.substrate, "The specimen does not stand on a substrate plane");
  cmd->add_option("--specimen-scale", args->specimen_options.scale,
                  "Scale of the procedural specimen")
      ->capture_default_str();
  cmd->add_option("--sphere-level", args->specimen_options.sphere_subdivisions,
                  "Icosphere subdivisions of pollen and SiC")
      ->capture_default_str();
  cmd->add_option("--specimen-class", args->specimen_class,
                  "Class in the manifest: TPL, pollen, SiC, other (default: from the specimen)");
  cmd->add_option("--seed", o.seed, "Random seed (same seed, same dataset)")->capture_default_str();
  cmd->callback([args] {
    if (args->specimen.empty() == args->mesh.empty())
      throw CLI::ValidationError("simulate", "give exactly one of --specimen and --mesh");
  });
  return {cmd, [args] {
            args->specimen_options.seed = args->options.seed;
            return RunSimulate(*args);
          }};
}

}  // namespace semfield::cli
