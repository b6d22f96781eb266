// `semfield reconstruct DATASET -o OUT`: parse the settings, run the library's Reconstruct,
// report progress, then the report; Ctrl-C or SIGTERM stops it at the next step with a
// checkpoint (or after the extraction, or a view's maps), resumable with --resume.
#include <spdlog/spdlog.h>

#include "commands.h"
#include "progress.h"
#include "semfield/pipeline/reconstruct.h"
#include "semfield/pipeline/settings.h"
#include "semfield/report/report.h"

namespace semfield::cli {
namespace {

struct ReconstructArgs {
  std::string dataset, output, config;
  std::vector<std::string> overrides;
  bool resume = false, overwrite = false;
};

int RunReconstruct(const ReconstructArgs& args) {
  const Dataset dataset = ReadDataset(args.dataset);
  ReconstructionOptions options = ReconstructionSettings(dataset, args.config, args.overrides);
  options.resume = args.resume;
  options.overwrite = args.overwrite;
  ReconstructionSummary summary;
  int signal = 0;
  {
    ProgressLog log(true);
    summary = Reconstruct(options, dataset, args.output, &log);
    signal = log.signal();
  }
  if (summary.termination == ReconstructionSummary::Termination::kStopped) {
    spdlog::warn("interrupted: {}; continue with --resume", summary.BriefReport());
    return 128 + signal;
  }
  spdlog::info("{}", summary.BriefReport());
  spdlog::info("report: {}", WriteReport(ResultFolder::Open(args.output)).page.string());
  return 0;
}

}  // namespace

Command AddReconstructCommand(CLI::App& app) {
  auto args = std::make_shared<ReconstructArgs>();
  CLI::App* cmd = app.add_subcommand("reconstruct",
                                     "Reconstruct the surface of a dataset (NFH-SEM, SPEC §5–§8)");
  cmd->add_option("dataset", args->dataset, "Dataset folder")->required();
  cmd->add_option("-o,--output", args->output, "Output folder")->required();
  cmd->add_option("--config", args->config, "YAML file of settings (dotted keys or nested maps)");
  cmd->add_flag("--resume", args->resume, "Continue from OUTPUT's newest complete checkpoint");
  cmd->add_flag("--overwrite", args->overwrite,
                "Start afresh in an OUTPUT that holds an earlier run (removes its outputs)");
  cmd->add_option("overrides", args->overrides,
                  "Settings as key=value, e.g. train.steps=500 loss.bse=0");
  return {cmd, [args] { return RunReconstruct(*args); }};
}

}  // namespace semfield::cli
