#include "semfield/workflow/batch.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/core/memory_budget.h"
#include "semfield/core/text.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/output_folder.h"
#include "semfield/pipeline/reconstruct.h"
#include "semfield/pipeline/settings.h"

extern char** environ;

namespace semfield {

// The workflow's files (batch/), embedded at build time by cmake/EmbedText.cmake.
extern const char kBatchSnakefile[];
extern const char kBatchScript[];
extern const char kBatchSlurmStatus[];

namespace fs = std::filesystem;

namespace {

// Names OUT keeps for itself beside the specimens' folders.
const std::set<std::string> kReservedNames = {"logs",        "workflow",   "config.json",
                                              "summary.csv", "index.html", "outputs.json"};

void CheckName(const std::string& name, const std::string& where) {
  const bool fit =
      !name.empty() && name.size() <= 100 && name.front() != '.' &&
      std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
      });
  if (!fit)
    throw InputError(where + ": the specimen name '" + name +
                     "' must be letters, digits, '.', '_' or '-' (not first), 100 at most: it "
                     "names the specimen's folder and jobs");
  if (kReservedNames.contains(name))
    throw InputError(where + ": the specimen name '" + name + "' is the batch's own folder name");
}

std::vector<std::string> Words(std::string_view text) {
  std::vector<std::string> words;
  std::istringstream in{std::string(text)};
  for (std::string word; in >> word;) words.push_back(word);
  return words;
}

fs::path Resolve(const fs::path& base, std::string_view cell) {
  const fs::path path{std::string(cell)};
  return fs::absolute(path.is_absolute() ? path : base / path).lexically_normal();
}

// A settings cell: `semfield run` options (--name=value, --flag) and reconstruction settings
// (key=value, checked here against a default reconstruction's table, so that a mistyped key
// is named before any job runs).
void ReadSettings(std::string_view cell, const fs::path& base, BatchSpecimen& specimen,
                  const std::string& where) {
  ReconstructionOptions check;  // the specimen class is known after import: any will do
  check.training.weights = check.training.WeightsFor(SpecimenClass::kOther);
  try {
    for (const std::string& word : Words(cell)) {
      if (word.starts_with("-")) {
        if (!word.starts_with("--") || word.size() < 3)
          throw InputError("'" + word +
                           "' is no `semfield run` option (write them as --name=value or --flag)");
        const auto eq = word.find('=');
        const std::string name = word.substr(0, eq);
        if (name == "--overwrite" || name == "--until" || name == "--output")
          throw InputError("'" + word +
                           "' is the batch's to set: each specimen's run folder is its own, "
                           "continued by every batch");
        // A file an option names is found from the table's folder, as the files are (the
        // jobs run in the batch folder).
        static const std::set<std::string> kPathOptions = {
            "--views",     "--config",          "--calibration", "--colmap",
            "--metashape", "--metashape-depth", "--coarse-mesh"};
        if (kPathOptions.contains(name) && eq != std::string::npos && eq + 1 < word.size())
          specimen.options.push_back(name + "=" + Resolve(base, word.substr(eq + 1)).string());
        else
          specimen.options.push_back(word);
        continue;
      }
      ApplyOverride(check, word);
      specimen.settings.push_back(word);
    }
    check.Check();
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

void CheckSpecimen(const BatchSpecimen& s, const std::string& where) {
  if (!fs::is_directory(s.files))
    throw InputError(where + ": " + s.files.string() +
                     " is not a folder (the specimen's microscope files)");
  if (!s.truth.empty() && !fs::is_directory(s.truth / "truth"))
    throw InputError(where + ": " + s.truth.string() +
                     " is not a simulated dataset with truth/ (the truth to evaluate against)");
}

std::vector<BatchSpecimen> ReadFolderOfFolders(const fs::path& folder) {
  std::vector<BatchSpecimen> specimens;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.starts_with(".")) continue;
    // A batch's own output folder inside the folder of folders is no specimen.
    if (fs::exists(entry.path() / "config.json") &&
        fs::exists(entry.path() / "workflow" / "Snakefile"))
      continue;
    BatchSpecimen s;
    s.name = name;
    s.files = fs::absolute(entry.path()).lexically_normal();
    CheckName(name, folder.string());
    specimens.push_back(std::move(s));
  }
  std::sort(specimens.begin(), specimens.end(),
            [](const BatchSpecimen& a, const BatchSpecimen& b) { return a.name < b.name; });
  if (specimens.empty())
    ThrowFileError(folder,
                   "holds no folder: a batch folder holds one folder of files per specimen");
  return specimens;
}

std::vector<BatchSpecimen> ReadCsvTable(const fs::path& table) {
  std::ifstream in(table);
  if (!in) ThrowFileError(table, "cannot be opened");
  const fs::path base = fs::absolute(table).parent_path();
  std::vector<std::string> header;
  std::map<std::string, int> column;
  std::vector<BatchSpecimen> specimens;
  std::set<std::string> names;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (line == 1 && text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);  // a spreadsheet's BOM
    if (Trim(text).empty() || Trim(text).starts_with("#")) continue;
    std::vector<std::string> cells;
    std::istringstream cells_in(text);
    for (std::string cell; std::getline(cells_in, cell, ',');) cells.emplace_back(Trim(cell));
    if (!text.empty() && text.back() == ',') cells.emplace_back();
    const std::string where = fmt::format("{}:{}", table.string(), line);
    if (header.empty()) {
      for (std::size_t c = 0; c < cells.size(); ++c) {
        const std::string name = Lower(cells[c]);
        if (name != "specimen" && name != "files" && name != "settings" && name != "truth")
          throw InputError(where + ": unknown column '" + cells[c] +
                           "' (the columns are specimen, files, settings, truth)");
        if (!column.emplace(name, static_cast<int>(c)).second)
          throw InputError(where + ": the column '" + cells[c] + "' appears twice");
      }
      if (!column.contains("specimen") || !column.contains("files"))
        throw InputError(where + ": the header must name the columns specimen and files");
      header = cells;
      continue;
    }
    // Empty cells past the header's (a spreadsheet's trailing commas) are no cells.
    while (cells.size() > header.size() && cells.back().empty()) cells.pop_back();
    if (cells.size() > header.size())
      throw InputError(fmt::format("{}: {} cells, the header has {} (a comma inside a cell?)",
                                   where, cells.size(), header.size()));
    cells.resize(header.size());
    auto cell = [&](const std::string& name) -> std::string {
      return column.contains(name) ? cells[column.at(name)] : "";
    };
    BatchSpecimen s;
    s.name = cell("specimen");
    CheckName(s.name, where);
    if (!names.insert(s.name).second)
      throw InputError(where + ": the specimen '" + s.name + "' appears twice");
    if (cell("files").empty()) throw InputError(where + ": no files folder for " + s.name);
    s.files = Resolve(base, cell("files"));
    if (!cell("truth").empty()) s.truth = Resolve(base, cell("truth"));
    ReadSettings(cell("settings"), base, s, where);
    CheckSpecimen(s, where);
    specimens.push_back(std::move(s));
  }
  if (specimens.empty())
    ThrowFileError(table, "names no specimen (a CSV table: specimen,files[,settings][,truth])");
  return specimens;
}

std::string Quoted(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                              "0123456789_-./=:@%+,") == std::string::npos)
    return word;
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// The program on PATH, or empty.
fs::path FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / program;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

pid_t g_child = 0;
extern "C" void ForwardSignal(int signal) {
  if (g_child > 0) kill(g_child, signal);
}

// Runs `command` (its output on ours) and returns its exit status (128 + N for signal N).
// SIGINT and SIGTERM meanwhile go to it (Snakemake then cancels its jobs), and this process
// waits for it to end.
int Spawn(const std::vector<std::string>& command) {
  std::vector<char*> argv;
  for (const std::string& word : command) argv.push_back(const_cast<char*>(word.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int error = posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (error != 0)
    throw InputError(fmt::format("{} could not be started: {}", command[0], std::strerror(error)));
  g_child = pid;
  struct sigaction forward = {}, previous_int = {}, previous_term = {};
  forward.sa_handler = ForwardSignal;
  sigaction(SIGINT, &forward, &previous_int);
  sigaction(SIGTERM, &forward, &previous_term);
  int status = 0;
  int waited = 0;
  while ((waited = waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
  }
  const int wait_error = errno;
  sigaction(SIGINT, &previous_int, nullptr);
  sigaction(SIGTERM, &previous_term, nullptr);
  g_child = 0;
  if (waited < 0) throw std::runtime_error("waitpid: " + std::string(std::strerror(wait_error)));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// In the table's order, which the summary keeps.
nlohmann::ordered_json Config(const std::vector<BatchSpecimen>& specimens,
                              const BatchOptions& options, const fs::path& program) {
  nlohmann::ordered_json list = nlohmann::ordered_json::object();
  for (const BatchSpecimen& s : specimens)
    list[s.name] = {{"files", s.files.string()},
                    {"options", s.options},
                    {"settings", s.settings},
                    {"truth", s.truth.empty() ? nlohmann::ordered_json(nullptr)
                                              : nlohmann::ordered_json(s.truth.string())}};
  return {
      {"semfield", program.string()},           {"threads", options.threads},
      {"time_minutes", options.time_minutes},   {"prepare_memory_mb", options.prepare_memory_mb},
      {"memory_margin", options.memory_margin}, {"specimens", list}};
}

// Snakemake formats the sbatch line as a template: a user's braces stay braces.
std::string Literal(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '{' ? "{{" : c == '}' ? "}}" : std::string(1, c);
  return out;
}

// The sbatch line Snakemake submits each job with (its {placeholders} are Snakemake's).
std::string SbatchCommand(const SlurmSubmission& slurm) {
  std::string command =
      "sbatch --parsable --requeue --job-name=semfield-{rule}-{wildcards.specimen} "
      "--cpus-per-task={threads} --mem={resources.mem_mb} --time={resources.runtime} "
      "--output=logs/{wildcards.specimen}/slurm-{rule}-%j.out --open-mode=append";
  // BatchOptions::Check keeps spaces, quotes and braces out of these two.
  if (!slurm.partition.empty()) command += " --partition=" + slurm.partition;
  if (!slurm.account.empty()) command += " --account=" + slurm.account;
  for (const std::string& option : slurm.sbatch) command += " " + Literal(Quoted(option));
  return command;
}

}  // namespace

std::vector<BatchSpecimen> ReadBatchTable(const fs::path& table) {
  if (fs::is_directory(table)) return ReadFolderOfFolders(table);
  if (!fs::exists(table)) ThrowFileError(table, "not found (a CSV table or a folder of folders)");
  return ReadCsvTable(table);
}

void BatchOptions::Check() const {
  if (threads < 1 || threads > 1024) ThrowSettingError("threads", "must be in [1, 1024]");
  if (cores < 0 || cores > 100000) ThrowSettingError("cores", "must be in [0, 100000]");
  if (time_minutes < 1 || time_minutes > 525600)
    ThrowSettingError("time", "must be 1 minute to a year");
  if (prepare_memory_mb < 64 || prepare_memory_mb > (1 << 24))
    ThrowSettingError("prepare-memory", "must be 64 MB to 16 TB");
  if (!(memory_margin >= 1 && memory_margin <= 10))
    ThrowSettingError("memory-margin", "must be in [1, 10]: the estimate is an upper bound");
  if (slurm) {
    if (slurm->jobs < 1 || slurm->jobs > 100000)
      ThrowSettingError("jobs", "must be in [1, 100000]");
    const std::pair<const char*, const std::string*> names[] = {{"partition", &slurm->partition},
                                                                {"account", &slurm->account}};
    for (const auto& [setting, name] : names)
      if (name->find_first_of(" \t\n'\"{}") != std::string::npos)
        ThrowSettingError(setting, "'" + *name + "' holds a space, quote or brace");
  }
}

BatchSummary RunBatch(const fs::path& table, const fs::path& output, const BatchOptions& options) {
  options.Check();
  const std::vector<BatchSpecimen> specimens = ReadBatchTable(table);
  const fs::path out = fs::weakly_canonical(fs::absolute(output));
  // Snakemake runs its local jobs after an unquoted `cd` into the folder.
  if (out.string().find_first_of(" \t\n'\"\\") != std::string::npos)
    ThrowFileError(out, "a batch folder's path may hold no space, quote or backslash");
  for (const BatchSpecimen& s : specimens) {
    const fs::path files = fs::weakly_canonical(s.files);
    const auto [end, ignored] = std::mismatch(files.begin(), files.end(), out.begin(), out.end());
    if (end == files.end())
      ThrowFileError(out, "lies inside the files of specimen " + s.name + " (" + s.files.string() +
                              "): the next import would read the batch's outputs");
  }
  const fs::path program =
      options.program.empty() ? fs::read_symlink("/proc/self/exe") : fs::absolute(options.program);
  if (access(program.c_str(), X_OK) != 0)
    ThrowFileError(program, "is not a program this machine can run (the semfield jobs run)");
  const fs::path snakemake = FindOnPath("snakemake");
  if (snakemake.empty())
    throw InputError(
        "snakemake is not on PATH: the batch is a Snakemake workflow (Debian: apt-get install "
        "snakemake)");
  if (options.slurm && FindOnPath("sbatch").empty())
    throw InputError("sbatch is not on PATH: --slurm submits the jobs with Slurm's sbatch");

  // The folder contract of every command (docs/reliability.md): one batch at a time, its jobs
  // reading config.json and workflow/ until they end; another command's folder only with
  // overwrite. A later batch continues the folder and records the specimens the table added.
  OutputFolder folder(out, "batch");
  std::vector<std::string> outputs = {"config.json", "workflow",    "logs",
                                      ".snakemake",  "summary.csv", "index.html"};
  for (const BatchSpecimen& s : specimens) outputs.push_back(s.name);
  if (folder.previous_command() == "batch")
    folder.Record(outputs);
  else
    folder.StartFresh(outputs, options.overwrite);
  fs::create_directories(out / "workflow");
  WriteTextAtomically(out / "workflow" / "Snakefile", kBatchSnakefile);
  WriteTextAtomically(out / "workflow" / "batch.py", kBatchScript);
  WriteTextAtomically(out / "workflow" / "slurm_status.py", kBatchSlurmStatus);
  WriteTextAtomically(out / "config.json", Config(specimens, options, program).dump(2) + "\n");

  BatchSummary summary;
  summary.specimens = static_cast<int>(specimens.size());
  summary.command = {snakemake.string(),
                     "--snakefile",
                     (out / "workflow" / "Snakefile").string(),
                     "--directory",
                     out.string(),
                     "--configfile",
                     (out / "config.json").string(),
                     "--keep-going",
                     "--nocolor"};
  std::vector<std::string>& c = summary.command;
  if (options.slurm) {
    // No --rerun-incomplete: it would keep Snakemake from taking up the jobs an earlier,
    // interrupted batch left running on the cluster, and submit them twice.
    c.insert(
        c.end(),
        {"--jobs", std::to_string(options.slurm->jobs), "--cluster", SbatchCommand(*options.slurm),
         "--cluster-status", "python3 " + Quoted((out / "workflow" / "slurm_status.py").string()),
         "--cluster-cancel", "scancel", "--latency-wait", "60", "--local-cores", "1"});
  } else {
    const int cores = options.cores > 0
                          ? options.cores
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    // Snakemake holds the jobs' memory requests to this only when told it.
    const std::int64_t memory_mb = AvailableMemoryBytes() / (1 << 20);
    c.insert(c.end(), {"--rerun-incomplete", "--cores", std::to_string(cores), "--resources",
                       "mem_mb=" + std::to_string(memory_mb)});
  }
  if (options.dry_run) c.push_back("--dry-run");
  c.insert(c.end(), options.snakemake.begin(), options.snakemake.end());
  std::string line;
  for (const std::string& word : c) line += (line.empty() ? "" : " ") + Quoted(word);
  spdlog::info("batch of {} specimens: {}", specimens.size(), line);
  // A summary written by this batch, not left by an earlier one (with room for file systems
  // that keep coarse times).
  const auto started = fs::file_time_type::clock::now() - std::chrono::seconds(2);
  summary.exit_status = Spawn(c);
  for (const BatchSpecimen& s : specimens)
    summary.done += fs::exists(out / s.name / "summary.json");
  auto written = [&](const fs::path& path) {
    std::error_code error;
    return fs::exists(path) && fs::last_write_time(path, error) >= started && !error;
  };
  if (written(out / "summary.csv")) summary.table = out / "summary.csv";
  if (written(out / "index.html")) summary.page = out / "index.html";
  return summary;
}

}  // namespace semfield
