// `semfield reconstruct DATASET -o OUT`: parse the settings, run the library's Reconstruct,
// report progress; Ctrl-C or SIGTERM stops it at the next step with a checkpoint (or after the
// extraction, or a view's maps), resumable with --resume.
#include <atomic>
#include <csignal>

#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/pipeline/reconstruct.h"
#include "semfield/pipeline/settings.h"
#include "semfield/report/report.h"
#include "stages.h"

namespace semfield::cli {
namespace {

std::atomic<int> g_signal{0};
extern "C" void OnSignal(int signal) { g_signal = signal; }

struct ReconstructArgs {
  std::string dataset, output, config;
  std::vector<std::string> overrides;
  bool resume = false, overwrite = false;
};

class ProgressLog : public ReconstructionObserver {
 public:
  void OnProgress(const ReconstructionProgress& p) override {
    const StepStats& s = *p.last;
    spdlog::info(
        "step {:>5}/{}  loss {:.4f}  depth {:.4f}  eik {:.4f}  bse {:.4f}  s {:.1f}  rays {}  "
        "{:.0f} k samples/s  ETA {:.0f} s",
        p.step, p.total_steps, s.loss, s.depth, s.eikonal, s.bse, s.s, s.rays,
        p.samples_per_second / 1e3, p.eta_seconds);
  }
  bool StopRequested() override { return g_signal != 0; }
};

}  // namespace

int ReconstructWithProgress(const Dataset& dataset, ReconstructionOptions& options,
                            const std::string& output) {
  options.settings_record = DumpConfig(options);
  g_signal = 0;
  const auto previous_int = std::signal(SIGINT, OnSignal);
  const auto previous_term = std::signal(SIGTERM, OnSignal);
  ProgressLog log;
  const ReconstructionSummary summary = Reconstruct(options, dataset, output, &log);
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
  if (summary.termination == ReconstructionSummary::Termination::kStopped) {
    spdlog::warn("interrupted: {}", summary.BriefReport());
    return 128 + g_signal;
  }
  spdlog::info("{}", summary.BriefReport());
  const ReportSummary report = WriteReport(output, dataset);
  spdlog::info("report: {}", report.page.string());
  return 0;
}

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
  return {cmd, [args] {
            const Dataset dataset = ReadDataset(args->dataset);
            ReconstructionOptions options =
                ReconstructionSettings(dataset, args->config, args->overrides);
            options.resume = args->resume;
            options.overwrite = args->overwrite;
            return ReconstructWithProgress(dataset, options, args->output);
          }};
}

}  // namespace semfield::cli
