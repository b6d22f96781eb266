// `semfield estimate DATASET [key=value …]`: the memory and time a reconstruction of the
// dataset with these settings will take on this machine (EstimateReconstruction), and the
// request a batch job makes for it.
#include <omp.h>

#include <cmath>
#include <cstdio>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "semfield/core/memory_budget.h"
#include "semfield/io/dataset.h"
#include "semfield/pipeline/reconstruct.h"
#include "semfield/pipeline/settings.h"

namespace semfield::cli {
namespace {

struct EstimateArgs {
  std::string dataset, config;
  std::vector<std::string> overrides;
  int calibration_steps = 20;
  bool json = false;
  bool memory_only = false;
};

// "1:02:03".
std::string Clock(double seconds) {
  const long s = std::lround(std::ceil(seconds));
  char text[32];
  std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  return text;
}

nlohmann::json MemoryItems(const MemoryEstimate& memory) {
  nlohmann::json items = nlohmann::json::array();
  for (const MemoryEstimate::Item& item : memory.items())
    items.push_back({{"setting", item.setting}, {"what", item.what}, {"bytes", item.bytes}});
  return items;
}

void PrintMemory(const MemoryEstimate& memory) {
  std::printf("memory, at most (the estimate `semfield reconstruct` checks): %s\n",
              GiB(memory.TotalBytes()).c_str());
  for (const MemoryEstimate::Item& item : memory.items())
    if (item.bytes >= 1 << 20)
      std::printf("  %10s  %-28s %s\n", GiB(item.bytes).c_str(),
                  item.setting.empty() ? "(the dataset)" : item.setting.c_str(), item.what.c_str());
}

int RunEstimate(const EstimateArgs& args) {
  // JSON alone on stdout, for scripts: the log (a dataset's warnings) goes to stderr.
  if (args.json) spdlog::set_default_logger(spdlog::stderr_color_mt("estimate"));
  const Dataset dataset = ReadDataset(args.dataset);
  const ReconstructionOptions options =
      ReconstructionSettings(dataset, args.config, args.overrides);
  if (args.memory_only && args.json && !dataset.HasBse()) {
    // What a batch asks: an SE-only series has no NFH-SEM reconstruction to estimate.
    std::printf("%s\n", nlohmann::json{{"memory_bytes", nullptr},
                                       {"reason", "an SE-only acquisition: no NFH-SEM"}}
                            .dump(2)
                            .c_str());
    return 0;
  }
  if (args.memory_only) {
    const MemoryEstimate memory = EstimateReconstructionMemory(options, dataset);
    if (args.json) {
      std::printf("%s\n", nlohmann::json{{"memory_bytes", memory.TotalBytes()},
                                         {"memory_items", MemoryItems(memory)}}
                              .dump(2)
                              .c_str());
    } else {
      PrintMemory(memory);
    }
    return 0;
  }
  const ReconstructionEstimate e = EstimateReconstruction(options, dataset, args.calibration_steps);
  const double total = e.setup_seconds + e.TrainingSeconds();
  const int threads = omp_get_max_threads();
  if (args.json) {
    std::printf("%s\n", nlohmann::json{{"memory_bytes", e.memory.TotalBytes()},
                                       {"memory_items", MemoryItems(e.memory)},
                                       {"setup_seconds", e.setup_seconds},
                                       {"seconds_per_step", e.seconds_per_step},
                                       {"measured_steps", e.measured_steps},
                                       {"steps", e.steps},
                                       {"training_seconds", e.TrainingSeconds()},
                                       {"seconds", total},
                                       {"threads", threads},
                                       {"calibration_peak_rss_bytes", e.peak_rss_bytes}}
                            .dump(2)
                            .c_str());
    return 0;
  }
  PrintMemory(e.memory);
  std::printf(
      "time on this machine (%d threads): %s = setup %.1f s + %d steps × %.3f s "
      "(measured over %d steps), then the mesh and the view maps, not timed here (a tenth "
      "more at 1024 x 768: bench/README.md \"Estimates\")\n",
      threads, Clock(total).c_str(), e.setup_seconds, e.steps, e.seconds_per_step,
      e.measured_steps);
  std::printf("for a batch job: --mem=%.0fM --cpus-per-task=%d --time=%s\n",
              std::ceil(e.memory.TotalBytes() / (1024.0 * 1024)), threads,
              Clock(1.25 * total + 60).c_str());
  return 0;
}

}  // namespace

Command AddEstimateCommand(CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "estimate", "Memory and time a reconstruction of DATASET will take on this machine");
  cmd->add_option("dataset", args->dataset, "Dataset folder")->required();
  cmd->add_option("--config", args->config, "YAML file of settings (dotted keys or nested maps)");
  cmd->add_option("--calibration-steps", args->calibration_steps,
                  "Training steps timed (after 3 to warm up)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the estimate as JSON");
  cmd->add_flag("--memory-only", args->memory_only,
                "The memory alone, from the sizes (no training step is timed, nothing large is "
                "allocated): what a batch job asks for");
  cmd->add_option("overrides", args->overrides,
                  "Settings as key=value, e.g. train.steps=500 render.target_samples=65536");
  return {cmd, [args] { return RunEstimate(*args); }};
}

}  // namespace semfield::cli
