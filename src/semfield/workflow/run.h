#pragma once
// `semfield run` as one call: a microscope's files to a mesh, import (OUT/import) → coarse
// geometry (OUT/dataset) → reconstruction (OUT/reconstruction) → its report. OUT/stages.json
// records which stages are done for which files and settings, so that the same call again
// continues where the last one stopped (an interrupted reconstruction resumes from its
// checkpoint).
//
// What the reconstruction stage is depends on the acquisition (docs/acquisitions.md): a tilt
// series with BSE segments gets NFH-SEM's; a single view of a segmented detector gets
// photometric stereo (baseline/photometric_stereo.h, no coarse stage: there is no second view
// to match); a tilt series of SE images alone gets the coarse stage's stereo, fused and
// refined by the SE images' shading (baseline/se_shading.h; NFH-SEM's photometric refinement
// needs BSE segments).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "semfield/acquisition/import.h"
#include "semfield/pipeline/reconstruct.h"
#include "semfield/workflow/baseline_result.h"
#include "semfield/workflow/coarse_dataset.h"

namespace semfield {

enum class RunStage { kImport, kCoarse, kReconstruct };
template <>
struct EnumNames<RunStage> {
  static constexpr std::string_view kWhat = "run stage";
  static constexpr EnumName<RunStage> kNames[] = {{RunStage::kImport, "import"},
                                                  {RunStage::kCoarse, "coarse"},
                                                  {RunStage::kReconstruct, "reconstruct"}};
};

struct RunOptions {
  ImportOptions import;  // its coarse_depth is not used: the run makes its own
  CoarseOptions coarse;
  std::filesystem::path config;        // YAML file of reconstruction settings; empty: none
  std::vector<std::string> overrides;  // reconstruction settings, "key=value"
  // A single view: photometric stereo's settings, and the detector calibration it may use (a
  // bse_parameters.json; empty: the image's own).
  PhotometricStereoOptions photometric;
  std::filesystem::path calibration;
  // Start afresh in a folder that holds another run (its outputs are removed); otherwise a
  // run of other files or settings there is refused, naming what differs.
  bool overwrite = false;
  bool report = true;  // the reconstruction's report at the end
  // The last stage this call runs: a batch stops after the coarse stage to estimate the
  // reconstruction's memory (`semfield estimate`) before it asks the cluster for it.
  RunStage until = RunStage::kReconstruct;

  void Check() const;  // InputError naming the setting
};

// The reconstruction's progress and stops, and each stage as it starts or is found done.
class RunObserver : public ReconstructionObserver {
 public:
  // `done_seconds`: the stage was done by an earlier call, in that many seconds.
  virtual void OnStage(RunStage stage, std::optional<double> done_seconds) {}
};

struct RunSummary {
  bool continued = false;                               // an earlier call's stages were found done
  std::optional<ImportSummary> import;                  // when this call imported
  std::optional<CoarseDatasetSummary> coarse;           // when this call made the coarse dataset
  std::optional<ReconstructionSummary> reconstruction;  // when this call reconstructed
  std::optional<BaselineSummary> photometric;           // a single view, when this call ran it
  std::optional<BaselineSummary> se_stereo;             // SE only, when this call made it
  bool finished = false;  // every stage up to `until` done (false: the reconstruction was stopped)
  std::filesystem::path import_folder, dataset, result;  // OUT/import, dataset, reconstruction
  std::optional<std::filesystem::path> report;           // the report's page, when written
};

// InputError naming the file or setting for what a stage refuses, and for a folder that
// holds another run (unless `overwrite`), naming the file or setting that differs.
RunSummary Run(const std::filesystem::path& files, const std::filesystem::path& output,
               const RunOptions& options, RunObserver* observer = nullptr);

}  // namespace semfield
