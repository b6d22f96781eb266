// `semfield simulate`: an SEM dataset with ground truth from a procedural specimen or a
// mesh file (SPEC §9; SimulateAcquisition), and, with --tiff, the acquisition as a
// microscope's files.
#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/workflow/simulated_acquisition.h"

namespace semfield::cli {
namespace {

struct SimulateArgs {
  std::string specimen, mesh, output, projection = "orthographic", detector = "4Q", views,
                                      specimen_class, tiff, exported;
  std::vector<double> azimuths;
  std::vector<int> size{1024, 768};
  int tiff_bits = 16;
  SimulatedAcquisitionOptions options;
};

int RunSimulate(SimulateArgs& args) {
  SimulatedAcquisitionOptions& o = args.options;
  SimulationOptions& s = o.simulation;
  s.width = args.size.at(0);
  s.height = args.size.at(1);
  s.projection = ParseEnum<Projection>(args.projection);
  s.detector_type = ParseEnum<DetectorType>(args.detector);
  s.detector.segment_azimuths_deg =
      args.azimuths.empty() ? DefaultSegmentAzimuthsDeg(s.detector_type) : args.azimuths;
  if (!args.views.empty()) s.views = ParseViewTilts(args.views);
  if (!args.specimen.empty()) o.specimen = ParseEnum<ProceduralSpecimen>(args.specimen);
  o.mesh = args.mesh;
  if (!args.specimen_class.empty())
    o.specimen_class = ParseEnum<SpecimenClass>(args.specimen_class);
  if (!args.tiff.empty())
    o.tiff = VendorTiffOptions{.vendor = ParseEnum<Vendor>(args.tiff), .bits = args.tiff_bits};
  if (!args.exported.empty()) o.export_format = ParseEnum<ImageFormat>(args.exported);
  const SimulatedAcquisitionSummary summary = SimulateAcquisition(
      o, args.output,
      [](int done, int total) { spdlog::info("view {}/{} rendered", done, total); });
  spdlog::info("wrote {}: {}x{} px, {}", args.output, s.width, s.height, summary.BriefReport());
  return 0;
}

}  // namespace

Command AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd =
      app.add_subcommand("simulate", "Simulate an SEM dataset with ground truth (SPEC §9)");
  SimulationOptions& o = args->options.simulation;
  auto option = [cmd](const char* name, auto& value, const char* help) {
    cmd->add_option(name, value, help)->capture_default_str();
  };
  auto* source = cmd->add_option("--specimen", args->specimen,
                                 "Procedural specimen: terrace, woodpile, pollen, sic, indent, "
                                 "knot, mushroom, bridge, wall, plate");
  cmd->add_option("--mesh", args->mesh, "Specimen mesh file (.obj, .stl, .ply)")->excludes(source);
  option("--mesh-unit", args->options.mesh_unit, "Unit of the mesh file: nm, um, mm, m");
  option("--mesh-scale", args->options.mesh_scale, "Extra scale applied to the mesh");
  cmd->add_option("-o,--output", args->output, "Output dataset folder")->required();
  cmd->add_flag("--overwrite", args->options.overwrite,
                "Replace what another command or the user left in the folder");
  cmd->add_option("--size", args->size, "Image WIDTH HEIGHT (pixels)")
      ->expected(2)
      ->capture_default_str();
  option("--projection", args->projection, "orthographic or pinhole");
  option("--pixel-size", o.pixel_size_um, "µm per pixel (0: fit the specimen)");
  option("--pinhole-distance", o.pinhole_distance_widths,
         "Pinhole camera distance, in image widths");
  option("--tilt-min", o.stage.tilt_min_deg, "Lowest stage tilt, degrees");
  option("--tilt-max", o.stage.tilt_max_deg, "Highest stage tilt, degrees");
  cmd->add_flag("--single-axis-stage", o.stage.single_axis,
                "Second series on a stage with one tilt axis: rotated 90°, then tilted about x");
  cmd->add_option(
      "--tiff", args->tiff,
      "Also write the acquisition as a microscope's TIFFs into OUT/tiff: zeiss, fei, "
      "tescan, hitachi or jeol (needs --single-axis-stage, or --views about x or none)");
  option("--tiff-bits", args->tiff_bits, "Bits per sample of those TIFFs: 8 or 16");
  cmd->add_option("--export", args->exported,
                  "Also write it as exports without metadata into OUT/export: png, jpeg or bmp "
                  "(8-bit, with the views.csv that gives tilts and pixel size; needs "
                  "--single-axis-stage)");
  option("--tilt-step", o.stage.tilt_step_deg, "Stage tilt step, degrees");
  cmd->add_option("--views", args->views,
                  "Explicit views instead of the tilt plan: x:-10,y:5,none:0");
  option("--detector", args->detector, "BSE detector layout: 4Q or 3Q");
  cmd->add_option("--azimuths", args->azimuths, "Segment azimuths, degrees (default: SPEC §1)");
  option("--inner-radius", o.detector.inner_radius_mm, "Detector inner radius, mm");
  option("--outer-radius", o.detector.outer_radius_mm, "Detector outer radius, mm");
  option("--detector-below", o.detector.below_pole_piece_mm,
         "Detector plane below the pole piece, mm");
  option("--working-distance", o.detector.working_distance_mm, "Working distance, mm");
  option("--segment-gap", o.detector.gap_deg, "Gap between segments, degrees");
  option("--shadow-rays", o.shadow_rays_per_segment, "Shadow rays per segment and pixel");
  cmd->add_flag("--shadow-early-out", o.shadow_early_out,
                "Skip a segment's other shadow rays when its 16 probes are all clear (faster, "
                "slightly biased toward no shadow)");
  option("--bse-noise", o.bse_noise_sigma, "BSE noise σ, intensity units (0..1)");
  option("--bse-brightest", o.bse.brightest, "Brightest shadow-free BSE intensity");
  cmd->add_flag("!--no-se", o.se_images, "Do not write SE images");
  cmd->add_flag("!--no-bse", o.bse_images,
                "Do not write BSE segment images: an SE-only acquisition");
  option("--se-noise", o.se.noise_sigma, "SE noise σ, intensity units");
  option("--se-side", o.se.side_gain, "Weight of the side-detector term in SE images");
  option("--coarse-voxel", o.coarse.voxel_um, "Coarse geometry voxel, µm");
  option("--coarse-blur", o.coarse.blur_um, "Coarse geometry blur σ, µm");
  option("--coarse-noise", o.coarse.noise_amplitude_um,
         "Coarse geometry displacement RMS per axis, µm");
  option("--coarse-wavelength", o.coarse.noise_wavelength_um,
         "Coarse geometry displacement wavelength, µm");
  option("--coarse-holes", o.coarse.holes, "Holes in the coarse geometry");
  option("--coarse-hole-fraction", o.coarse.hole_fraction,
         "More holes until this fraction of the specimen's coarse surface is cut away");
  option("--coarse-hole-radius", o.coarse.hole_radius_um, "Hole radius, µm");
  cmd->add_flag("!--no-substrate", o.substrate, "The specimen does not stand on a substrate plane");
  option("--specimen-scale", args->options.specimen_options.scale,
         "Scale of the procedural specimen");
  option("--sphere-level", args->options.specimen_options.sphere_subdivisions,
         "Icosphere subdivisions of pollen and SiC");
  cmd->add_option("--specimen-class", args->specimen_class,
                  "Class in the manifest: TPL, pollen, SiC, other (default: from the specimen)");
  option("--seed", o.seed, "Random seed (same seed, same dataset)");
  cmd->callback([args] {
    if (args->specimen.empty() == args->mesh.empty())
      throw CLI::ValidationError("simulate", "give exactly one of --specimen and --mesh");
  });
  return {cmd, [args] { return RunSimulate(*args); }};
}

}  // namespace semfield::cli
