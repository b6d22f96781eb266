// `semfield heightmap RESULT [--view N]`: a view's height map of a reconstruction (the top
// view by default) as Gwyddion GSF, 32-bit float TIFF and a colour picture.
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/core/error.h"
#include "semfield/io/dataset.h"
#include "semfield/io/dataset_fingerprint.h"
#include "semfield/io/mesh_io.h"
#include "semfield/measure/height_map.h"
#include "semfield/plot/line_chart.h"
#include "semfield/report/report.h"

namespace semfield::cli {
namespace {

namespace fs = std::filesystem;

struct HeightMapArgs {
  std::string result, mesh = "mesh.ply", output;
  int view = 0;  // 1-based; 0: the view looking most nearly straight down
};

int RunHeightMap(const HeightMapArgs& args) {
  const fs::path result = args.result;
  std::string made_from;
  if (!ReadDatasetRecord(result, &made_from))
    ThrowFileError(result / "dataset.json",
                   "not found: RESULT must be the output folder of semfield reconstruct or "
                   "baseline (its views' cameras are the dataset's)");
  const Dataset dataset = ReadDataset(made_from);
  int index = args.view - 1;
  if (args.view == 0) {
    index = TopViewIndex(dataset);
  } else if (args.view > static_cast<int>(dataset.views.size())) {
    ThrowSettingError("--view", fmt::format("{} is not a view of {} (1…{})", args.view, made_from,
                                            dataset.views.size()));
  }
  const View& view = dataset.views[index];
  const double um = dataset.manifest.um_per_unit.value_or(1.0);
  if (!dataset.manifest.um_per_unit)
    spdlog::warn("{} gives no um_per_unit: the height map is in scene units, not µm", made_from);
  const std::string stem = ViewFileStem(view.index);
  const HeightMap map = HeightMapOfView(ReadMesh(result / args.mesh), view.camera, um,
                                        fmt::format("height, view {}", stem));
  const fs::path folder = args.output.empty() ? result / "heightmaps" : fs::path(args.output);
  WriteGsf(folder / (stem + ".gsf"), map);
  WriteHeightTiff(folder / (stem + ".tif"), map);
  WriteColourMap(folder / (stem + ".png"), map.height,
                 fmt::format("height map, view {} ({}x{} px of {:.4g} um)", stem, map.Width(),
                             map.Height(), map.pixel_um),
                 "height (µm)", map.pixel_um);
  int missing = 0;
  for (Eigen::Index i = 0; i < map.height.size(); ++i) missing += std::isnan(map.height.data()[i]);
  spdlog::info("view {}: {}x{} px of {:.4g} µm, {} without surface → {}/{}.{{gsf,tif,png}}", stem,
               map.Width(), map.Height(), map.pixel_um, missing, folder.string(), stem);
  return 0;
}

}  // namespace

Command AddHeightMapCommand(CLI::App& app) {
  auto args = std::make_shared<HeightMapArgs>();
  CLI::App* cmd = app.add_subcommand(
      "heightmap", "A view's height map of a reconstruction: Gwyddion GSF, float TIFF, picture");
  cmd->add_option("result", args->result, "Output folder of semfield reconstruct or baseline")
      ->required();
  cmd->add_option("--view", args->view, "View number (default: the one looking most straight down)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--mesh", args->mesh, "Mesh inside RESULT, in scene units")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output,
                  "Folder for NNN.gsf, NNN.tif, NNN.png "
                  "(default RESULT/heightmaps)");
  return {cmd, [args] { return RunHeightMap(*args); }};
}

}  // namespace semfield::cli
