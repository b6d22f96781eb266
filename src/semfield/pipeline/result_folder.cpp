#include "semfield/pipeline/result_folder.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/output_folder.h"
#include "semfield/pipeline/reconstruct.h"
#include "semfield/pipeline/settings.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

constexpr char kCheckpoint[] = "checkpoint";
constexpr char kPartial[] = "checkpoint.partial";
constexpr char kPrevious[] = "checkpoint.previous";

}  // namespace

ResultFolder::ResultFolder(fs::path path) : path_(std::move(path)) {}

ResultFolder::DatasetRecord ResultFolder::ReadDatasetRecord() const {
  const fs::path record = dataset_record();
  if (!fs::is_directory(path_))
    ThrowFileError(path_, "is not a folder (a result folder is needed)");
  if (!fs::exists(record))
    ThrowFileError(record,
                   "not found: not a result folder (semfield reconstruct and semfield baseline "
                   "write one)");
  try {
    std::ifstream in(record);
    const nlohmann::json j = nlohmann::json::parse(in);
    return {j.at("dataset").get<std::string>(), DatasetFingerprint::FromJson(j.at("fingerprint"))};
  } catch (const std::exception& e) {  // nlohmann's errors and std::stoull's
    ThrowFileError(record, std::string("corrupt: ") + e.what());
  }
}

ResultFolder ResultFolder::Open(const fs::path& path) {
  if (HasUnfinishedReplacement(path))
    ThrowFileError(
        path,
        "was being given new results by a run that was stopped halfway (partly old, partly new): "
        "run that command into it again, which first finishes the replacement");
  ResultFolder result(path);
  const fs::path record = result.dataset_record();
  const auto [dataset_path, recorded] = result.ReadDatasetRecord();
  const std::string made_from = dataset_path.string();
  if (!fs::is_directory(made_from))
    ThrowFileError(record, "names the dataset " + made_from +
                               ", which is gone (the result needs the dataset it was made from)");
  try {
    result.dataset_ = ReadDataset(made_from);
  } catch (const InputError& e) {
    ThrowFileError(record,
                   "names the dataset " + made_from + ", which no longer reads: " + e.what());
  }
  const std::vector<std::string> differences = recorded.Differences(
      DatasetFingerprint::Of(*result.dataset_), "the result's", made_from + " now");
  if (!differences.empty())
    ThrowFileError(record, "was made from " + made_from +
                               ", which has changed since: " + differences.front() +
                               " (reconstruct it again, or restore the dataset)");
  return result;
}

const Dataset& ResultFolder::dataset() const {
  if (!dataset_) throw std::logic_error("ResultFolder::dataset: the folder was not opened");
  return *dataset_;
}

fs::path ResultFolder::view_maps(int view) const { return views() / (ViewFileStem(view) + ".npz"); }

fs::path ResultFolder::extraction(int resolution) const {
  return path_ / fmt::format("extract_{}", resolution);
}

bool ResultFolder::IsInside(const std::string& relative) {
  const fs::path p(relative);
  if (p.empty() || p.is_absolute()) return false;
  for (const fs::path& part : p.lexically_normal())
    if (part == "..") return false;
  return true;
}

std::vector<std::string> ResultFolder::MeshFiles(bool in_um) {
  std::vector<std::string> files = {kMesh, "mesh.obj"};
  if (in_um) files.insert(files.end(), {kMeshUm, "mesh_um.obj", "mesh_um.stl"});
  return files;
}

std::vector<std::string> ResultFolder::ReconstructionOutputs() {
  // metrics.json: `semfield eval`'s score of this folder, stale after a new run; report:
  // WriteReport's, after a finished run.
  std::vector<std::string> outputs = {
      "config.yaml",  "loss_history.csv",    kCheckpoint,      kPartial,
      kPrevious,      "bse_parameters.json", "bse_curves.csv", "views",
      "metrics.json", "dataset.json",        "run.json",       "report"};
  for (const std::string& mesh : MeshFiles(true)) outputs.push_back(mesh);
  return outputs;
}

std::vector<std::string> ResultFolder::BaselineOutputs() {
  std::vector<std::string> outputs = {"baseline.json", "metrics.json", "dataset.json"};
  for (const std::string& mesh : MeshFiles(true)) outputs.push_back(mesh);
  return outputs;
}

void ResultFolder::WriteDatasetRecord(const Dataset& dataset) const {
  const nlohmann::json j = {{"dataset", fs::absolute(dataset.root).string()},
                            {"fingerprint", DatasetFingerprint::Of(dataset).ToJson()}};
  WriteTextAtomically(dataset_record(), j.dump(2) + "\n");
}

void ResultFolder::WriteSettings(const ReconstructionOptions& options) const {
  WriteTextAtomically(settings(), DumpConfig(options));
}

bool ResultFolder::HasSettings() const { return fs::exists(settings()); }

ReconstructionOptions ResultFolder::ReadSettings(const std::vector<std::string>& overrides) const {
  if (!HasSettings())
    ThrowFileError(settings(), "not found: the run's settings are needed to rebuild its field");
  return ReconstructionSettings(dataset(), settings().string(), overrides);
}

void ResultFolder::WriteRunRecord(const ReconstructionSummary& s) const {
  const nlohmann::json j = {
      {"steps", s.end_step},
      {"start_step", s.start_step},
      {"resumed_from",
       s.resumed_from.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.resumed_from.string())},
      {"samples", s.samples},
      {"samples_per_second", s.training_seconds > 0 ? s.samples / s.training_seconds : 0.0},
      {"seconds",
       {{"setup", s.setup_seconds},
        {"training", s.training_seconds},
        {"training_phases",
         {{"occupancy", s.training_phases.occupancy},
          {"rays", s.training_phases.rays},
          {"march", s.training_phases.march},
          {"field", s.training_phases.field},
          {"losses", s.training_phases.losses},
          {"field_backward", s.training_phases.field_backward},
          {"optimiser", s.training_phases.optimiser}}},
        {"extraction", s.extraction_seconds},
        {"view_maps", s.view_map_seconds},
        {"total", s.seconds}}},
      {"final_loss", s.last_step.loss},
      {"depth_loss", s.depth_drift ? nlohmann::json{{"before_step", s.depth_drift->before_step},
                                                    {"before", s.depth_drift->before},
                                                    {"settled_step", s.depth_drift->settled_step},
                                                    {"settled", s.depth_drift->settled},
                                                    {"step", s.depth_drift->step},
                                                    {"now", s.depth_drift->now},
                                                    {"bse_entered", s.depth_drift->bse_entered},
                                                    {"bse_now", s.depth_drift->bse_now},
                                                    {"diverging", s.depth_drift->Diverging()}}
                                   : nlohmann::json(nullptr)},
      {"mesh",
       {{"triangles", s.triangles},
        {"triangles_extracted", s.triangles_extracted},
        {"components_kept", s.components_kept},
        {"components", s.components}}}};
  WriteTextAtomically(run_record(), j.dump(2) + "\n");
}

void ResultFolder::SaveCheckpoint(const Trainer& trainer) const {
  const fs::path current = path_ / kCheckpoint, partial = path_ / kPartial,
                 previous = path_ / kPrevious;
  fs::remove_all(partial);
  trainer.SaveCheckpoint(partial);
  if (fs::exists(current)) {
    fs::remove_all(previous);
    fs::rename(current, previous);
  }
  fs::rename(partial, current);
  fs::remove_all(previous);
}

std::vector<fs::path> ResultFolder::CheckpointsNewestFirst() const {
  std::vector<std::pair<int, fs::path>> found;
  for (const char* name : {kCheckpoint, kPartial, kPrevious})
    if (const auto step = Trainer::CheckpointStep(path_ / name))
      found.emplace_back(*step, path_ / name);
  std::stable_sort(found.begin(), found.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<fs::path> paths;
  for (const auto& [step, path] : found) paths.push_back(path);
  return paths;
}

bool ResultFolder::HasCheckpoint() const {
  for (const char* name : {kCheckpoint, kPartial, kPrevious})
    if (fs::exists(path_ / name)) return true;
  return false;
}

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path);
  if (!in) ThrowFileError(path, "cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

nlohmann::json ReadJsonOrNull(const fs::path& path) {
  if (!fs::exists(path)) return nullptr;
  try {
    return nlohmann::json::parse(ReadTextFile(path));
  } catch (const nlohmann::json::exception& e) {
    ThrowFileError(path, std::string("malformed: ") + e.what());
  }
}

}  // namespace semfield
