// `semfield heightmap RESULT [--view N]`: a view's height map of a result (the top view by
// default) as Gwyddion GSF, 32-bit float TIFF and a colour picture (WriteHeightMaps).
#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/workflow/height_maps.h"

namespace semfield::cli {
namespace {

struct HeightMapArgs {
  std::string result;
  HeightMapOptions options;
};

int RunHeightMap(const HeightMapArgs& args) {
  const ResultFolder result = ResultFolder::Open(args.result);
  const HeightMapSummary summary = WriteHeightMaps(result, args.options);
  if (summary.unit != "µm")
    spdlog::warn("{} gives no um_per_unit: the height map is in {}, not µm",
                 result.dataset().root.string(), summary.unit);
  spdlog::info("{}", summary.BriefReport());
  return 0;
}

}  // namespace

Command AddHeightMapCommand(CLI::App& app) {
  auto args = std::make_shared<HeightMapArgs>();
  CLI::App* cmd = app.add_subcommand(
      "heightmap", "A view's height map of a reconstruction: Gwyddion GSF, float TIFF, picture");
  cmd->add_option("result", args->result, "Output folder of semfield reconstruct or baseline")
      ->required();
  cmd->add_option("--view", args->options.view,
                  "View number (default: the one looking most straight down)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--mesh", args->options.mesh, "Mesh inside RESULT, in scene units")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->options.output,
                  "Folder for NNN.gsf, NNN.tif, NNN.png (default RESULT/heightmaps)");
  return {cmd, [args] { return RunHeightMap(*args); }};
}

}  // namespace semfield::cli
