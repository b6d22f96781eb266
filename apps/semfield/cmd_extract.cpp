// `semfield extract RESULT [--resolution N] [--roi …]`: a reconstruction's surface again from
// its checkpoint, at another resolution or in a region, without training.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/pipeline/reconstruct.h"
#include "semfield/pipeline/reconstruction_outputs.h"

namespace semfield::cli {
namespace {

struct ExtractArgs {
  std::string result, output;
  int resolution = 0;          // 0: the run's extract.resolution
  std::vector<double> roi_um;  // xmin ymin zmin xmax ymax zmax, or empty: the whole scene box
};

int RunExtract(const ExtractArgs& args) {
  const ResultFolder result = ResultFolder::Open(args.result);
  std::vector<std::string> overrides;
  if (args.resolution > 0)
    overrides.push_back(fmt::format("extract.resolution={}", args.resolution));
  // The settings the run recorded, so that the field is rebuilt as it was trained.
  const ReconstructionOptions options = result.ReadSettings(overrides);
  const Dataset& dataset = result.dataset();
  std::optional<SceneBox> region;
  if (!args.roi_um.empty())  // µm, or scene units where the dataset gives no scale
    region = RegionFromMicrometres(args.roi_um, dataset.manifest.um_per_unit.value_or(1.0));
  const std::filesystem::path output = args.output.empty()
                                           ? result.extraction(options.extract.resolution)
                                           : std::filesystem::path(args.output);
  ReconstructionSummary summary;
  const TriangleMesh mesh = ExtractFromCheckpoint(result, options, region, &summary);
  WriteMeshes(mesh, dataset.manifest.um_per_unit, output);
  spdlog::info("mesh: {} triangles ({} of {} components kept) at {}³ → {}", mesh.triangles.size(),
               summary.components_kept, summary.components, options.extract.resolution,
               output.string());
  return 0;
}

}  // namespace

Command AddExtractCommand(CLI::App& app) {
  auto args = std::make_shared<ExtractArgs>();
  CLI::App* cmd = app.add_subcommand(
      "extract", "Extract a reconstruction's surface again from its checkpoint (no training)");
  cmd->add_option("result", args->result, "Output folder of semfield reconstruct")->required();
  cmd->add_option("--resolution", args->resolution,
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
  return {cmd, [args] { return RunExtract(*args); }};
}

}  // namespace semfield::cli
