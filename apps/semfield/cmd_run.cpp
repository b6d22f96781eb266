// `semfield run TIFF_DIR -o OUT`: a microscope's TIFFs to a mesh in one command: import
// (OUT/import), coarse geometry (OUT/dataset), reconstruction (OUT/reconstruction). OUT/run.json
// records which stages are done for these files and settings: run again to continue where it
// stopped (an interrupted reconstruction resumes from its checkpoint).
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "import_args.h"
#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/output_folder.h"
#include "semfield/pipeline/settings.h"
#include "stages.h"

namespace semfield::cli {
namespace {

namespace fs = std::filesystem;

struct RunArgs {
  ImportArgs import;
  CoarseOptions coarse;
  std::string config;
  std::vector<std::string> overrides;
};

// What the run depends on: the acquisition's files (name, size, time) and the settings.
nlohmann::json RunInputs(const RunArgs& args) {
  nlohmann::json files = nlohmann::json::array();
  std::vector<fs::path> paths;
  for (const auto& entry : fs::directory_iterator(args.import.folder))
    if (entry.is_regular_file()) paths.push_back(entry.path());
  std::sort(paths.begin(), paths.end());
  for (const fs::path& p : paths)
    files.push_back({p.filename().string(), fs::file_size(p),
                     fs::last_write_time(p).time_since_epoch().count()});
  const ImportArgs& i = args.import;
  const StereoOptions& s = args.coarse.stereo;
  return {{"tiffs", fs::absolute(i.folder).string()},
          {"files", files},
          {"import",
           {i.views_csv, i.detector, i.projection, i.specimen_class, i.azimuths, i.crop_bottom,
            i.name, i.colmap, i.metashape, i.tilt}},
          {"coarse",
           {s.neighbours, s.window, s.downsample, s.max_neighbour_angle_deg,
            args.coarse.refine_poses, args.coarse.poses.out_of_plane}},
          {"reconstruct", {{"config", args.config}, {"overrides", args.overrides}}}};
}

int RunAll(const RunArgs& args) {
  if (!fs::is_directory(args.import.folder))
    ThrowFileError(args.import.folder, "is not a folder of TIFF files");
  const fs::path out = args.import.output;
  OutputFolder folder(out, "run");
  const fs::path record_path = out / "run.json";
  const nlohmann::json inputs = RunInputs(args);
  nlohmann::json record;
  if (fs::exists(record_path) && !args.import.overwrite) {
    try {
      std::ifstream in(record_path);
      record = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      ThrowFileError(record_path,
                     std::string("not readable: ") + e.what() + " (start afresh with --overwrite)");
    }
    if (record.value("inputs", nlohmann::json()) != inputs)
      ThrowFileError(out,
                     "holds a run of other files or settings: run again with the same ones "
                     "to continue it, or start afresh with --overwrite");
    spdlog::info("continuing the run in {}", out.string());
  } else {
    folder.StartFresh({"run.json", "import", "dataset", "reconstruction"}, args.import.overwrite);
    record = {
        {"format", "semfield-run/1"}, {"inputs", inputs}, {"stages", nlohmann::json::object()}};
    WriteTextAtomically(record_path, record.dump(2) + "\n");
  }
  const fs::path imported = out / "import", dataset_dir = out / "dataset",
                 reconstruction = out / "reconstruction";
  const char* kStages[] = {"import", "coarse", "reconstruct"};
  int status = 0;
  for (int stage = 0; stage < 3 && status == 0; ++stage) {
    const std::string name = kStages[stage];
    if (record["stages"].contains(name)) {
      spdlog::info("stage {}/3 {}: done ({:.0f} s)", stage + 1, name,
                   record["stages"][name]["seconds"].get<double>());
      continue;
    }
    spdlog::info("stage {}/3 {}", stage + 1, name);
    const auto start = std::chrono::steady_clock::now();
    if (name == "import") {
      // A fresh import folder each time: an import has no partial state worth keeping.
      LogImport(ImportAcquisition(args.import.folder, ToImportOptions(args.import), imported),
                imported.string());
    } else if (name == "coarse") {
      CoarseDatasetInto(imported.string(), dataset_dir.string(), args.coarse, true);
    } else {
      const Dataset dataset = ReadDataset(dataset_dir);
      ReconstructionOptions options = ReconstructionSettings(dataset, args.config, args.overrides);
      options.resume = HasResumableCheckpoint(reconstruction);
      options.overwrite = !options.resume;  // the run's own folder
      status = ReconstructWithProgress(dataset, options, reconstruction.string());
      if (status != 0) {
        spdlog::warn("run stopped in the reconstruction: run the same command again to resume");
        break;
      }
    }
    record["stages"][name] = {
        {"seconds",
         std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
    WriteTextAtomically(record_path, record.dump(2) + "\n");
  }
  if (status == 0) spdlog::info("run done: the mesh is {}", (reconstruction / "mesh.ply").string());
  return status;
}

}  // namespace

Command AddRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "A microscope's TIFFs to a mesh: import, coarse geometry, reconstruction (resumable)");
  cmd->add_option("folder", args->import.folder, "Folder of .tif files (and views.csv)")
      ->required();
  cmd->add_option("-o,--output", args->import.output,
                  "Run folder (import/, dataset/, reconstruction/, run.json)")
      ->required();
  cmd->add_flag("--overwrite", args->import.overwrite,
                "Start afresh in a folder that holds another run (removes its outputs)");
  AddImportOptions(cmd, args->import);
  AddCoarseOptions(cmd, args->coarse);
  cmd->add_option("--config", args->config, "YAML file of reconstruction settings");
  cmd->add_option("overrides", args->overrides,
                  "Reconstruction settings as key=value, e.g. train.steps=500");
  return {cmd, [args] { return RunAll(*args); }};
}

}  // namespace semfield::cli
