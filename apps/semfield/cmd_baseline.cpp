// `semfield baseline tsdf|photometric DATASET -o OUT`: the two non-neural baselines of
// SPEC §11 (RunBaseline), written as a result folder that `semfield eval OUT --truth DATASET`
// scores like a reconstruction.
#include <spdlog/spdlog.h>

#include "commands.h"
#include "import_args.h"
#include "semfield/workflow/baseline_result.h"

namespace semfield::cli {
namespace {

struct BaselineArgs {
  std::string dataset, output;
  BaselineOptions options;
};

void AddCommon(CLI::App* cmd, BaselineArgs& args) {
  cmd->add_option("dataset", args.dataset, "Dataset folder")->required();
  cmd->add_option("-o,--output", args.output, "Output folder")->required();
  cmd->add_flag("--overwrite", args.options.overwrite, "Replace another command's outputs there");
}

// The SE shading refinement's options (`run` on SE only uses their defaults).
void AddSeShadingOptions(CLI::App* cmd, SeShadingOptions& o) {
  cmd->add_option("--se-exponent", o.exponent,
                  "Start of the secant law's exponent n (SE ∝ 1/cosⁿθ), learned from the mesh")
      ->capture_default_str();
  cmd->add_option("--se-max-incidence", o.max_incidence_deg,
                  "Views seeing a vertex more obliquely than this (degrees) are not used")
      ->capture_default_str();
  cmd->add_option("--se-prior", o.prior_deg,
                  "Spread of the fused mesh's normals (degrees): the prior where views say little")
      ->capture_default_str();
  cmd->add_option("--se-detail-wavelength", o.detail_wavelength,
                  "Wavelength (mesh edges) above which the fused positions hold")
      ->capture_default_str();
  cmd->add_option("--se-blur", o.image_blur_px,
                  "σ of the Gaussian the SE images are sampled through, pixels")
      ->capture_default_str();
  cmd->add_option("--se-log-noise", o.log_noise, "σ of log SE about the model")
      ->capture_default_str();
  cmd->add_option("--se-rounds", o.rounds, "Rounds of normal fit and vertex update")
      ->capture_default_str();
}

}  // namespace

void AddPhotometricOptions(CLI::App* cmd, PhotometricStereoOptions& p,
                           std::filesystem::path& calibration) {
  cmd->add_option("--view", p.view, "1-based view (0: the top view)")->capture_default_str();
  cmd->add_option("--min-signal", p.min_signal,
                  "Mean segment intensity (0..1) below which a pixel is dropped")
      ->capture_default_str();
  cmd->add_option("--max-slope", p.max_slope, "Longest slope kept (tan of the largest tilt)")
      ->capture_default_str();
  cmd->add_option("--max-misfit", p.max_misfit,
                  "RMS misfit (relative to the signal) above which a pixel's segments are taken "
                  "as shadowed (4 segments and more)")
      ->capture_default_str();
  cmd->add_flag("!--keep-azimuths", p.estimate_azimuths,
                "Keep the dataset's segment azimuths instead of estimating the layout from the "
                "image (user-given azimuths are always kept)");
  cmd->add_option("--calibration", calibration,
                  "bse_parameters.json of an earlier reconstruction of the same detector (at the "
                  "same brightness and contrast): its model instead of the image's own")
      ->check(CLI::ExistingFile);
  cmd->add_option_function<std::string>(
         "--integration",
         [&p](const std::string& v) { p.integrator = ParseEnum<SlopeIntegrator>(v); },
         "poisson (masked least squares) or fourier (Frankot-Chellappa)")
      ->default_str("poisson");
  cmd->add_option_function<std::string>(
         "--form", [&p](const std::string& v) { p.form = ParseEnum<FormRemoval>(v); },
         "Form removed from the height: none, plane or quadratic")
      ->default_str("none");
}

Command AddBaselineCommand(CLI::App& app) {
  auto args = std::make_shared<BaselineArgs>();
  CLI::App* cmd =
      app.add_subcommand("baseline", "Non-neural baselines of SPEC §11, scored by `semfield eval`");
  cmd->require_subcommand(1);

  CLI::App* tsdf = cmd->add_subcommand(
      "tsdf", "Coarse geometry alone: the depth maps fused into a TSDF and meshed");
  AddCommon(tsdf, *args);
  tsdf->add_option("--voxel-size", args->options.tsdf.voxel_size,
                   "Voxel edge, scene units (0: max(scene box / 512, pixel footprint))")
      ->capture_default_str();
  tsdf->add_option("--truncation", args->options.tsdf.truncation,
                   "Truncation band half-width, voxels")
      ->capture_default_str();

  CLI::App* se_shading = cmd->add_subcommand(
      "se-shading",
      "The TSDF's mesh refined by the SE images' shading across the views (SE-only series)");
  AddCommon(se_shading, *args);
  AddSeShadingOptions(se_shading, args->options.se_shading);

  CLI::App* photometric = cmd->add_subcommand(
      "photometric", "One view of a segmented BSE detector to a height field (photometric stereo)");
  AddCommon(photometric, *args);
  AddPhotometricOptions(photometric, args->options.photometric, args->options.calibration);

  return {cmd, [args, tsdf, se_shading] {
            args->options.method = tsdf->parsed()         ? BaselineMethod::kTsdf
                                   : se_shading->parsed() ? BaselineMethod::kSeShading
                                                          : BaselineMethod::kPhotometric;
            const BaselineSummary summary = RunBaseline(args->dataset, args->output, args->options);
            spdlog::info("{}", summary.BriefReport());
            return 0;
          }};
}

}  // namespace semfield::cli
