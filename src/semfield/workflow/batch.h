#pragma once
// `semfield batch`: many acquisitions at once, each from its microscope's files to a measured
// mesh (`semfield run`, `semfield measure`, and `semfield eval` where the table names a
// truth), then a summary over all of them (OUT/summary.csv, OUT/index.html with each
// specimen's picture, status, time and key figures). The work is a Snakemake workflow
// (batch/Snakefile, which the program carries and writes into OUT/workflow), run on this
// machine or as Slurm jobs; each reconstruction job asks for the memory `semfield estimate`
// gives (docs/batch.md).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace semfield {

struct BatchSpecimen {
  std::string name;                   // its folder OUT/NAME: letters, digits, '.', '_', '-'
  std::filesystem::path files;        // the folder of the microscope's files (absolute)
  std::vector<std::string> options;   // `semfield run`'s options: "--name=value" or "--flag"
  std::vector<std::string> settings;  // reconstruction settings: "key=value"
  std::filesystem::path truth;        // a simulated dataset to evaluate against; empty: none
};

// The specimens of a CSV table (a header naming the columns specimen and files, optionally
// settings and truth; settings are separated by spaces; relative paths are relative to the
// table's folder) or of a folder of folders (one specimen per folder inside, named after it).
// InputError naming the file, line and column: no specimen, a name used twice or not fit for
// a folder, a folder or truth that does not exist, a setting the reconstruction refuses.
std::vector<BatchSpecimen> ReadBatchTable(const std::filesystem::path& table);

struct SlurmSubmission {
  std::string partition, account;   // empty: the cluster's defaults
  int jobs = 100;                   // at most this many jobs queued or running at once
  std::vector<std::string> sbatch;  // more sbatch options, e.g. "--qos=long"
};

struct BatchOptions {
  int threads = 2;  // of each job (OpenMP threads; Slurm's --cpus-per-task)
  int cores = 0;    // a local batch: the cores its jobs share (0: this machine's)
  // Each job's time limit (Slurm's --time). A reconstruction stopped by it (or by a requeue
  // or a preemption: SIGTERM, then SIGKILL after the cluster's KillWait) leaves a checkpoint,
  // from which the next batch continues.
  int time_minutes = 240;
  int prepare_memory_mb = 4096;          // the jobs of import and coarse geometry, measure and eval
  double memory_margin = 1.1;            // a reconstruction job asks for its estimate times this
  std::optional<SlurmSubmission> slurm;  // none: run on this machine
  bool dry_run = false;                  // Snakemake's: say what would run, run nothing
  bool overwrite = false;  // into another command's folder: its outputs are removed first
  std::vector<std::string> snakemake;  // more Snakemake arguments, passed as they are
  std::filesystem::path program;       // the semfield every job runs; empty: this one

  void Check() const;  // InputError naming the setting
};

struct BatchSummary {
  std::vector<std::string> command;   // the Snakemake command line it ran
  int exit_status = 0;                // Snakemake's
  int specimens = 0, done = 0;        // done: every stage, with its summary.json
  std::filesystem::path table, page;  // OUT/summary.csv and OUT/index.html, once written
};

// Writes OUT/config.json (the specimens and options) and OUT/workflow, then runs Snakemake
// in OUT. The same call again continues: Snakemake runs what failed or is missing, and each
// reconstruction resumes its checkpoint. One specimen failing does not stop the others; the
// summary says where and why it failed. InputError naming the file or setting for what
// ReadBatchTable refuses, an OUT inside a specimen's files or holding another command's
// outputs (unless `overwrite`), another batch running there, or no snakemake on PATH.
BatchSummary RunBatch(const std::filesystem::path& table, const std::filesystem::path& output,
                      const BatchOptions& options);

}  // namespace semfield
