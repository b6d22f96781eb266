// `semfield extract RESULT [--resolution N] [--roi …]`: a reconstruction's surface again from
// its checkpoint, at another resolution or in a region, without training (ExtractAgain).
#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/workflow/extraction.h"

namespace semfield::cli {
namespace {

struct ExtractArgs {
  std::string result, output;
  std::vector<double> roi_um;  // xmin ymin zmin xmax ymax zmax, or empty: the whole scene box
  ExtractAgainOptions options;
};

int RunExtract(ExtractArgs& args) {
  if (!args.roi_um.empty()) args.options.region = RegionFromMicrometres(args.roi_um, 1.0);
  args.options.output = args.output;
  spdlog::info("{}", ExtractAgain(args.result, args.options).BriefReport());
  return 0;
}

}  // namespace

Command AddExtractCommand(CLI::App& app) {
  auto args = std::make_shared<ExtractArgs>();
  CLI::App* cmd = app.add_subcommand(
      "extract", "Extract a reconstruction's surface again from its checkpoint (no training)");
  cmd->add_option("result", args->result, "Output folder of semfield reconstruct")->required();
  cmd->add_option("--resolution", args->options.resolution,
                  "Fine grid samples along the longest axis (default: the run's "
                  "extract.resolution)")
      ->check(CLI::Range(8, 4096));
  cmd->add_option("--roi", args->roi_um,
                  "Only inside XMIN YMIN ZMIN XMAX YMAX ZMAX, µm (scene units if the dataset "
                  "gives no µm scale)")
      ->expected(6);
  cmd->add_option(
      "-o,--output", args->output,
      "Folder for mesh.ply, mesh.obj, mesh_um.{ply,obj,stl} (default RESULT/extract_N)");
  cmd->add_flag("--overwrite", args->options.overwrite,
                "Replace meshes in the output folder that no semfield extract wrote");
  return {cmd, [args] { return RunExtract(*args); }};
}

}  // namespace semfield::cli
