// `semfield coarse DATASET -o OUT`: coarse geometry from the dataset's own images
// (CoarseDataset, docs/coarse.md).
#include <spdlog/spdlog.h>

#include "commands.h"
#include "import_args.h"
#include "semfield/workflow/coarse_dataset.h"

namespace semfield::cli {

void AddCoarseOptions(CLI::App* cmd, CoarseOptions& options) {
  cmd->add_flag("--keep-poses{false}", options.refine_poses,
                "Keep the cameras as they are (else the drift and the rotation about the beam are "
                "refined by bundle adjustment)");
  cmd->add_flag("--refine-tilts", options.poses.out_of_plane,
                "Also refine the rotations out of the image plane (the stage's tilts)");
  StereoOptions& s = options.stereo;
  cmd->add_option("--neighbours", s.neighbours, "Views compared with each view")
      ->capture_default_str();
  cmd->add_option("--window", s.window, "ZNCC window, pixels (odd)")->capture_default_str();
  cmd->add_option("--downsample", s.downsample,
                  "Stereo on images reduced 1, 2 or 4 times (0: automatic, at least 512 px wide)")
      ->capture_default_str();
  cmd->add_option("--max-neighbour-angle", s.max_neighbour_angle_deg,
                  "Largest angle between compared views, degrees")
      ->capture_default_str();
}

namespace {

struct CoarseArgs {
  std::string dataset, output;
  bool keep_azimuths = false;
  CoarseDatasetOptions options;
};

}  // namespace

Command AddCoarseCommand(CLI::App& app) {
  auto args = std::make_shared<CoarseArgs>();
  CLI::App* cmd = app.add_subcommand(
      "coarse",
      "Coarse depth and segment azimuths from a dataset's own images (multi-view stereo)");
  cmd->add_option("dataset", args->dataset, "Dataset folder (cameras and images)")->required();
  cmd->add_option("-o,--output", args->output, "Dataset folder to write")->required();
  cmd->add_flag("--overwrite", args->options.overwrite,
                "Replace what another command or the user left in the folder");
  cmd->add_flag("--keep-azimuths", args->keep_azimuths,
                "Keep the dataset's segment azimuths (else estimated, unless user-given)");
  AddCoarseOptions(cmd, args->options.coarse);
  return {cmd, [args] {
            args->options.coarse.estimate_azimuths = !args->keep_azimuths;
            const CoarseDatasetSummary summary =
                CoarseDataset(args->dataset, args->output, args->options);
            spdlog::info("{}", summary.BriefReport());
            return 0;
          }};
}

}  // namespace semfield::cli
