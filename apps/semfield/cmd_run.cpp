// `semfield run FILES -o OUT`: a microscope's files to a mesh in one command (Run: import,
// coarse geometry, reconstruction, report; resumable). Run again to continue where it stopped.
#include <spdlog/spdlog.h>

#include "commands.h"
#include "import_args.h"
#include "progress.h"
#include "semfield/workflow/run.h"

namespace semfield::cli {
namespace {

struct RunArgs {
  std::string folder, output, config;
  ImportArgs import;
  RunOptions options;
};

int RunAll(RunArgs& args) {
  args.options.import = ToImportOptions(args.import);
  args.options.config = args.config;
  ProgressLog log(false);  // signals are caught from the reconstruct stage on
  const RunSummary summary = Run(args.folder, args.output, args.options, &log);
  if (summary.continued) spdlog::info("continued the run in {}", args.output);
  if (summary.import) {
    spdlog::info("imported {} into {}", summary.import->BriefReport(),
                 summary.import_folder.string());
    for (const std::string& assumption : summary.import->assumptions)
      spdlog::warn("assumed: {}", assumption);
  }
  if (!summary.finished) {
    spdlog::warn("run stopped in the reconstruction ({}): run the same command again to resume",
                 summary.reconstruction->BriefReport());
    return 128 + log.signal();
  }
  if (args.options.until != RunStage::kReconstruct) {
    spdlog::info("run done up to the {} stage in {}", ToString(args.options.until), args.output);
    return 0;
  }
  if (summary.reconstruction) spdlog::info("{}", summary.reconstruction->BriefReport());
  if (summary.photometric) spdlog::info("one view: {}", summary.photometric->BriefReport());
  if (summary.se_stereo) spdlog::info("SE only: {}", summary.se_stereo->BriefReport());
  if (summary.report) spdlog::info("report: {}", summary.report->string());
  spdlog::info("run done: the mesh is {}", ResultFolder(summary.result).mesh().string());
  return 0;
}

}  // namespace

Command AddRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "A microscope's TIFFs to a mesh: import, coarse geometry, reconstruction (resumable)");
  cmd->add_option("folder", args->folder, "Folder of .tif files (and views.csv)")->required();
  cmd->add_option("-o,--output", args->output,
                  "Run folder (import/, dataset/, reconstruction/, stages.json)")
      ->required();
  cmd->add_flag("--overwrite", args->options.overwrite,
                "Start afresh in a folder that holds another run (removes its outputs)");
  AddImportOptions(cmd, args->import);
  AddCoarseOptions(cmd, args->options.coarse);
  CLI::App* photometric = cmd->add_option_group(
      "One view", "A single view of a segmented detector: photometric stereo's settings");
  AddPhotometricOptions(photometric, args->options.photometric, args->options.calibration);
  cmd->add_option_function<std::string>(
         "--until", [args](const std::string& v) { args->options.until = ParseEnum<RunStage>(v); },
         "Last stage to run: import, coarse or reconstruct (the default); the same command "
         "without it continues")
      ->type_name("STAGE");
  cmd->add_option("--config", args->config, "YAML file of reconstruction settings");
  cmd->add_option("overrides", args->options.overrides,
                  "Reconstruction settings as key=value, e.g. train.steps=500");
  return {cmd, [args] { return RunAll(*args); }};
}

}  // namespace semfield::cli
