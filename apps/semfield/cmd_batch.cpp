// `semfield batch TABLE -o OUT [--slurm …]`: many specimens, each from its microscope's files to
// a measured mesh, then a summary over all (RunBatch: a Snakemake workflow, here or on Slurm).
#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/core/error.h"
#include "semfield/workflow/batch.h"

namespace semfield::cli {
namespace {

struct BatchArgs {
  std::string table, output;
  BatchOptions options;
  bool slurm = false;
  SlurmSubmission submission;
};

int RunBatchCommand(BatchArgs& args) {
  if (args.slurm) args.options.slurm = args.submission;
  const BatchSummary summary = RunBatch(args.table, args.output, args.options);
  if (args.options.dry_run) return summary.exit_status == 0 ? 0 : 1;
  const int not_done = summary.specimens - summary.done;
  if (!summary.page.empty())
    spdlog::info("summary: {} and {}", summary.table.string(), summary.page.string());
  else
    spdlog::error("Snakemake stopped before the summary: its output above says why");
  if (summary.exit_status != 0 || not_done > 0) {
    spdlog::error(
        "{} of {} specimens not done (Snakemake ended with {}): the summary says where and why; "
        "the same command again continues",
        not_done, summary.specimens, summary.exit_status);
    return 1;
  }
  spdlog::info("batch done: {} specimens", summary.specimens);
  return 0;
}

}  // namespace

Command AddBatchCommand(CLI::App& app) {
  auto args = std::make_shared<BatchArgs>();
  BatchOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand(
      "batch",
      "Many specimens, each from its files to a measured mesh, then a summary (Snakemake, here "
      "or on Slurm)");
  cmd->add_option("table", args->table,
                  "CSV table (specimen,files[,settings][,truth]) or a folder of folders")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "Batch folder (NAME/ per specimen, summary.csv, index.html, logs/)")
      ->required();
  cmd->add_option("--threads", o.threads, "Threads of each job")->capture_default_str();
  cmd->add_option("--cores", o.cores, "Here: the cores the jobs share (0: this machine's)")
      ->capture_default_str();
  cmd->add_option("--time", o.time_minutes, "Each job's time limit, minutes (Slurm's --time)")
      ->capture_default_str();
  cmd->add_option("--prepare-memory", o.prepare_memory_mb,
                  "MB for the jobs of import and coarse geometry, measure and eval")
      ->capture_default_str();
  cmd->add_option("--memory-margin", o.memory_margin,
                  "A reconstruction job asks for `semfield estimate` times this")
      ->capture_default_str();
  cmd->add_flag("-n,--dry-run", o.dry_run, "Say what would run; run nothing");
  cmd->add_flag("--overwrite", o.overwrite,
                "Into a folder that holds another command's outputs (removes them)");
  cmd->add_option("--program", o.program, "The semfield every job runs (default: this one)");
  CLI::App* slurm = cmd->add_option_group("Slurm", "Submit every job to Slurm (sbatch)");
  slurm->add_flag("--slurm", args->slurm, "Run the jobs on Slurm, not here");
  slurm->add_option("--partition", args->submission.partition, "sbatch --partition");
  slurm->add_option("--account", args->submission.account, "sbatch --account");
  slurm->add_option("--jobs", args->submission.jobs, "At most this many jobs in the queue at once")
      ->capture_default_str();
  slurm->add_option("--sbatch", args->submission.sbatch,
                    "More sbatch options, e.g. --sbatch=--qos=long (repeatable)");
  cmd->add_option("snakemake", o.snakemake,
                  "More Snakemake arguments after --, e.g. -- --forcerun run");
  return {
      cmd, [args] {
        if (!args->slurm && (!args->submission.partition.empty() ||
                             !args->submission.account.empty() || !args->submission.sbatch.empty()))
          throw InputError("--partition, --account and --sbatch are Slurm's: add --slurm");
        return RunBatchCommand(*args);
      }};
}

}  // namespace semfield::cli
