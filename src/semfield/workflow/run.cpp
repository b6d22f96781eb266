#include "semfield/workflow/run.h"

#include <algorithm>
#include <fstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/core/stopwatch.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/output_folder.h"
#include "semfield/pipeline/result_folder.h"
#include "semfield/pipeline/settings.h"
#include "semfield/report/report.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

constexpr char kRecordFile[] = "stages.json";
constexpr char kRecordFormat[] = "semfield-run-stages/1";
constexpr char kEarlierRecordFile[] = "run.json";  // semfield-run/1, before stages.json
constexpr char kImportFolder[] = "import";
constexpr char kDatasetFolder[] = "dataset";
constexpr char kResultFolder[] = "reconstruction";

nlohmann::json OptionalPath(const std::optional<fs::path>& path) {
  return path ? nlohmann::json(fs::absolute(*path).string()) : nlohmann::json(nullptr);
}

nlohmann::json FileStamp(const fs::path& path) {
  return {{"bytes", fs::file_size(path)},
          {"modified", fs::last_write_time(path).time_since_epoch().count()}};
}

// A single view's settings (photometric stereo).
nlohmann::json PhotometricInputs(const RunOptions& options) {
  const PhotometricStereoOptions& p = options.photometric;
  return {{"view", p.view},
          {"min_signal", p.min_signal},
          {"max_slope", p.max_slope},
          {"max_misfit", p.max_misfit},
          {"estimate_azimuths", p.estimate_azimuths},
          {"integration", ToString(p.integrator)},
          {"form", ToString(p.form)},
          {"calibration", options.calibration.empty()
                              ? nlohmann::json(nullptr)
                              : nlohmann::json(fs::absolute(options.calibration).string())},
          {"calibration_file",
           options.calibration.empty() ? nlohmann::json(nullptr) : FileStamp(options.calibration)}};
}

// What the run depends on: the acquisition's files (name, size, time) and the settings of
// every stage.
nlohmann::json RunInputs(const fs::path& files_folder, const RunOptions& options) {
  nlohmann::json files = nlohmann::json::object();
  for (const auto& entry : fs::directory_iterator(files_folder))
    if (entry.is_regular_file() && IsImportInput(entry.path()))
      files[entry.path().filename().string()] = FileStamp(entry.path());
  if (options.import.views_csv && fs::is_regular_file(*options.import.views_csv))
    files["views_csv " + fs::absolute(*options.import.views_csv).string()] =
        FileStamp(*options.import.views_csv);
  const ImportOptions& i = options.import;
  const StereoOptions& s = options.coarse.stereo;
  nlohmann::json inputs = {
      {"files_folder", fs::absolute(files_folder).string()},
      {"files", files},
      {"import",
       {{"detector", i.detector ? nlohmann::json(ToString(*i.detector)) : nlohmann::json(nullptr)},
        {"azimuths", i.segment_azimuths_deg},
        {"projection", ToString(i.projection)},
        {"crop_bottom", i.crop_bottom ? nlohmann::json(*i.crop_bottom) : nlohmann::json(nullptr)},
        {"tilt", i.tilts_deg},
        {"views_csv", OptionalPath(i.views_csv)},
        {"specimen_class", ToString(i.specimen)},
        {"name", i.name},
        {"colmap", OptionalPath(i.colmap_model)},
        {"metashape", OptionalPath(i.metashape_cameras)},
        {"metashape_depth", OptionalPath(i.metashape_depth)}}},
      {"coarse",
       {{"neighbours", s.neighbours},
        {"window", s.window},
        {"downsample", s.downsample},
        {"max_neighbour_angle_deg", s.max_neighbour_angle_deg},
        {"refine_poses", options.coarse.refine_poses},
        {"refine_tilts", options.coarse.poses.out_of_plane},
        {"estimate_azimuths", options.coarse.estimate_azimuths}}},
      {"photometric", PhotometricInputs(options)},
      {"reconstruct",
       {{"config", options.config.empty() ? "" : fs::absolute(options.config).string()},
        {"config_file",
         options.config.empty() ? nlohmann::json(nullptr) : FileStamp(options.config)},
        {"overrides", options.overrides}}}};
  // Recorded only when set, so that the records of runs from before it still match.
  if (i.pixel_units) inputs["import"]["pixel_units"] = true;
  if (i.estimate_tilts) inputs["import"]["tilt"] = "estimate";
  return inputs;
}

// The first way `now` differs from what `recorded` ran with, in words (both objects).
std::string FirstDifference(const nlohmann::json& recorded, const nlohmann::json& now) {
  const nlohmann::json& a = recorded.value("files", nlohmann::json::object());
  const nlohmann::json& b = now.at("files");
  for (const auto& [name, file] : b.items())
    if (!a.contains(name)) return "the file " + name + " is new";
  for (const auto& [name, file] : a.items()) {
    if (!b.contains(name)) return "the file " + name + " is gone";
    if (b.at(name) != file) return "the file " + name + " has changed";
  }
  for (const auto& [group, settings] : now.items()) {
    if (group == "files") continue;
    if (!recorded.contains(group)) return "the run's record lacks " + group;
    if (!settings.is_object() || !recorded.at(group).is_object()) {
      if (recorded.at(group) != settings) return group + " differs";
      continue;
    }
    for (const auto& [key, value] : settings.items())
      if (recorded.at(group).value(key, nlohmann::json()) != value)
        return fmt::format("{}.{} was {}, is {} now", group, key,
                           recorded.at(group).value(key, nlohmann::json()).dump(), value.dump());
  }
  return "its record is of another version";
}

// Whether `semfield import` wrote BSE segments (Q1), or an SE-only acquisition.
bool ImportedBse(const fs::path& import_folder) { return fs::is_directory(import_folder / "Q1"); }

// The views `semfield import` wrote (camera/NNN.npz), without reading their images.
int ImportedViews(const fs::path& import_folder) {
  int views = 0;
  for (const auto& entry : fs::directory_iterator(import_folder / "camera"))
    views += entry.path().extension() == ".npz";
  return views;
}

}  // namespace

void RunOptions::Check() const {
  import.Check();
  coarse.Check();
  photometric.Check("photometric.");
  if (!calibration.empty() && !fs::is_regular_file(calibration))
    ThrowFileError(calibration, "not found (the detector calibration, a bse_parameters.json)");
  if (!config.empty() && !fs::is_regular_file(config))
    ThrowFileError(config, "not found (the reconstruction's settings file)");
}

RunSummary Run(const fs::path& files_folder, const fs::path& output, const RunOptions& options,
               RunObserver* observer) {
  options.Check();
  if (!fs::is_directory(files_folder))
    ThrowFileError(files_folder, "is not a folder of a microscope's files");
  const std::vector<std::string> outputs = {kRecordFile, kImportFolder, kDatasetFolder,
                                            kResultFolder};
  CheckInputOutside(files_folder, output, outputs, "the folder of files it reads");
  OutputFolder folder(output, "run");
  const fs::path record_path = output / kRecordFile;
  const nlohmann::json inputs = RunInputs(files_folder, options);
  RunSummary summary;
  summary.import_folder = output / kImportFolder;
  summary.dataset = output / kDatasetFolder;
  summary.result = output / kResultFolder;
  nlohmann::json record;
  bool fresh = options.overwrite || !fs::exists(record_path);
  if (!fresh) {
    try {
      std::ifstream in(record_path);
      record = nlohmann::json::parse(in);
      if (record.at("format") != kRecordFormat) throw std::runtime_error("another format");
      if (!record.at("inputs").is_object()) throw std::runtime_error("no inputs");
      for (const auto& [stage, done] : record.at("stages").items())
        done.at("seconds").get<double>();
    } catch (const std::exception& e) {
      ThrowFileError(record_path,
                     std::string("not readable: ") + e.what() + " (start afresh with overwrite)");
    }
    // An earlier version recorded every file of the folder: only import's inputs count.
    nlohmann::json& files = record["inputs"]["files"];
    if (files.is_object())
      for (auto it = files.begin(); it != files.end();)
        it = !it.key().starts_with("views_csv ") && !IsImportInput(files_folder / it.key())
                 ? files.erase(it)
                 : std::next(it);
    // A record from before single views were run has no photometric settings: it ran with
    // what are the defaults now.
    if (!record["inputs"].contains("photometric"))
      record["inputs"]["photometric"] = PhotometricInputs(RunOptions{});
    nlohmann::json recorded = record.at("inputs");
    // The reconstruction's settings may change as `reconstruct --resume` allows (more steps,
    // output settings): its stage is then run again, resuming, and its checkpoint refuses
    // what it cannot continue. The record says so at once, so that a stop inside that stage
    // is not taken for its end by the next run.
    // A single view's photometric settings likewise: its stage is quick and has no state.
    if (recorded.value("reconstruct", nlohmann::json()) != inputs.at("reconstruct") ||
        recorded.value("photometric", nlohmann::json()) != inputs.at("photometric")) {
      recorded["reconstruct"] = inputs.at("reconstruct");
      recorded["photometric"] = inputs.at("photometric");
      if (recorded == inputs) {
        record["stages"].erase(std::string(ToString(RunStage::kReconstruct)));
        record["inputs"] = inputs;
        WriteTextAtomically(record_path, record.dump(2) + "\n");
      }
    }
    if (record.at("inputs") == inputs) {
      summary.continued = true;
    } else if (record.at("stages").empty()) {
      // Nothing of it to continue (an import that failed on a damaged file, say): a batch
      // reruns the specimen once the file is mended.
      spdlog::info("run: the earlier run in {} finished no stage ({}): starting afresh",
                   output.string(), FirstDifference(record.at("inputs"), inputs));
      fresh = true;
    } else {
      ThrowFileError(record_path,
                     "records a run of other files or settings (" +
                         FirstDifference(record.at("inputs"), inputs) +
                         "): run again with the same ones to continue it, or start afresh with "
                         "overwrite");
    }
  }
  if (fresh) {
    // A run of an earlier version recorded its stages in run.json: starting afresh over it
    // would remove its checkpoints without a word.
    if (!options.overwrite && fs::exists(output / kEarlierRecordFile))
      ThrowFileError(output / kEarlierRecordFile,
                     "is the record of a run by an earlier version of semfield, which this one "
                     "cannot continue: start afresh with overwrite (which removes its outputs)");
    folder.StartFresh(outputs, options.overwrite || fs::exists(record_path));
    record = {{"format", kRecordFormat}, {"inputs", inputs}, {"stages", nlohmann::json::object()}};
    WriteTextAtomically(record_path, record.dump(2) + "\n");
  }
  for (const RunStage stage : {RunStage::kImport, RunStage::kCoarse, RunStage::kReconstruct}) {
    if (static_cast<int>(stage) > static_cast<int>(options.until)) break;
    const std::string name(ToString(stage));
    if (record["stages"].contains(name)) {
      if (observer) observer->OnStage(stage, record["stages"][name]["seconds"].get<double>());
      continue;
    }
    const bool single_view =
        stage != RunStage::kImport && ImportedViews(summary.import_folder) == 1;
    if (single_view && !ImportedBse(summary.import_folder))
      ThrowFileError(files_folder,
                     "holds one view of SE images alone: stereo needs two views (tilted a few "
                     "degrees apart), photometric stereo the segments of a BSE detector");
    if (stage == RunStage::kCoarse && single_view) {
      // One view has nothing to match: photometric stereo reads the imported view itself.
      record["stages"][name] = {{"seconds", 0.0}, {"skipped", "a single view"}};
      WriteTextAtomically(record_path, record.dump(2) + "\n");
      if (observer) observer->OnStage(stage, 0.0);
      continue;
    }
    if (observer) observer->OnStage(stage, std::nullopt);
    const Stopwatch clock;
    if (stage == RunStage::kReconstruct && single_view) {
      BaselineOptions baseline;
      baseline.method = BaselineMethod::kPhotometric;
      baseline.photometric = options.photometric;
      baseline.calibration = options.calibration;
      baseline.overwrite = true;  // the run's own folder
      summary.photometric = RunBaseline(summary.import_folder, summary.result, baseline);
      if (options.report)
        summary.report = WriteReport(summary.result, ReadDataset(summary.import_folder)).page;
    } else if (stage == RunStage::kReconstruct && !ImportedBse(summary.import_folder)) {
      // SE only: the surface is the SE images' stereo, fused, then refined by their shading
      // (the photometric refinement of NFH-SEM needs BSE segments).
      spdlog::warn(
          "run: an SE-only acquisition has no BSE segments, which NFH-SEM's photometric "
          "refinement needs: the result is the SE images' stereo, fused and refined by their "
          "shading");
      BaselineOptions baseline;
      baseline.method = BaselineMethod::kSeShading;
      baseline.overwrite = true;  // the run's own folder
      summary.se_stereo = RunBaseline(summary.dataset, summary.result, baseline);
      if (options.report)
        summary.report = WriteReport(summary.result, ReadDataset(summary.dataset)).page;
    } else if (stage == RunStage::kImport) {
      // A fresh import folder each time: an import has no partial state worth keeping.
      ImportOptions import = options.import;
      import.coarse_depth = nullptr;
      import.overwrite = false;
      summary.import = ImportAcquisition(files_folder, import, summary.import_folder);
    } else if (stage == RunStage::kCoarse) {
      summary.coarse = CoarseDataset(summary.import_folder, summary.dataset,
                                     {.coarse = options.coarse, .overwrite = true});
    } else {
      const Dataset dataset = ReadDataset(summary.dataset);
      ReconstructionOptions reconstruction =
          ReconstructionSettings(dataset, options.config.string(), options.overrides);
      reconstruction.resume = ResultFolder(summary.result).HasResumableCheckpoint();
      reconstruction.overwrite = !reconstruction.resume;  // the run's own folder
      summary.reconstruction = Reconstruct(reconstruction, dataset, summary.result, observer);
      if (summary.reconstruction->termination == ReconstructionSummary::Termination::kStopped)
        return summary;
      if (options.report) summary.report = WriteReport(summary.result, dataset).page;
    }
    record["stages"][name] = {{"seconds", clock.Seconds()}};
    WriteTextAtomically(record_path, record.dump(2) + "\n");
  }
  summary.finished = true;
  return summary;
}

}  // namespace semfield
