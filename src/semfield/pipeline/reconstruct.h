#pragma once
// One `semfield reconstruct` as a library call (SPEC §5–§8), shaped like Ceres' Solve:
// ReconstructionOptions → Reconstruct → ReconstructionSummary, with an observer for progress
// and interruption. It trains the model (resuming from the output's checkpoint if asked),
// extracts the zero level set, drops what no view sees, and writes every output of SPEC §8
// into the output folder (docs/reconstruction.md lists them).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>  // std::once_flag
#include <optional>
#include <string>

#include "semfield/core/memory_budget.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/geometry/surface_support.h"
#include "semfield/io/dataset.h"
#include "semfield/mesh/extract.h"
#include "semfield/pipeline/depth_drift.h"
#include "semfield/pipeline/reconstruction_outputs.h"
#include "semfield/pipeline/result_folder.h"
#include "semfield/train/model.h"
#include "semfield/train/trainer.h"
#include "semfield/train/training_options.h"

namespace semfield {

struct ReconstructionOptions {
  TrainingOptions training;
  ExtractionOptions extract;
  int checkpoint_every = 500;  // steps between checkpoints (0: only at the end and on a stop)
  int log_every = 50;          // steps between progress reports and loss-history flushes
  // Per-view output maps (SPEC §8) at every n-th pixel; 0: none. Rendering all 37 views at
  // full size costs about as much as a few hundred training steps.
  int view_map_stride = 1;
  // Drop the mesh's connected components that no view sees (the ray through every second
  // pixel of every view meets them nowhere first): surfaces the field forms inside the solid,
  // where rays end and nothing trains it, and the underside of the substrate.
  bool drop_unseen = true;
  // What the mesh files keep (surface_support.h): all of it, each vertex marked with its
  // support by the views, or only what the views support.
  SurfaceKeep keep = SurfaceKeep::kAll;
  // The output folder (docs/reliability.md): a fresh run refuses a folder that holds a
  // checkpoint; `resume` continues from its newest complete checkpoint (same settings);
  // `overwrite` first removes every output an earlier run recorded there. Neither is a
  // setting of the result: config.yaml records every other field (settings.h).
  bool resume = false;
  bool overwrite = false;

  void Check() const;  // InputError naming the setting by its key (train.steps, extract.band, ...)
};

// What a reconstruction with these options will take of memory at most: training, the
// extraction and the view maps (Reconstruct refuses one that does not fit what is available,
// naming the setting that takes most, before it writes anything). InputError for a dataset
// without BSE segments, which NFH-SEM does not reconstruct.
MemoryEstimate EstimateReconstructionMemory(const ReconstructionOptions& options,
                                            const Dataset& dataset);

// What a reconstruction will take, before it runs (`semfield estimate`, and the memory and
// time a batch job requests): the memory estimate above, and the time of the model's setup
// and of `calibration_steps` training steps measured on this machine, extrapolated to the
// run's steps. The first steps after the setup warm the caches and are not counted.
struct ReconstructionEstimate {
  MemoryEstimate memory;
  double setup_seconds = 0;     // building the model and its scene (measured)
  int measured_steps = 0;       // timed after the warm-up
  double seconds_per_step = 0;  // their mean
  int steps = 0;                // of the run (train.steps)
  double peak_rss_bytes = 0;    // of this process after the steps (a lower bound)

  double TrainingSeconds() const { return steps * seconds_per_step; }
};
ReconstructionEstimate EstimateReconstruction(const ReconstructionOptions& options,
                                              const Dataset& dataset, int calibration_steps);

struct ReconstructionProgress {
  int step = 0;  // steps done
  int total_steps = 0;
  const StepStats* last = nullptr;  // the step just done
  double elapsed_seconds = 0;       // since this run (not the resumed one) started training
  double eta_seconds = 0;           // of the remaining training steps, at this run's pace
  double samples_per_second = 0;
};

// Called from the thread that runs Reconstruct.
class ReconstructionObserver {
 public:
  virtual ~ReconstructionObserver() = default;
  // After every log_every-th step and after the last one.
  virtual void OnProgress(const ReconstructionProgress& progress) {}
  // Asked after every step, after the extraction and after each view's maps: true ends the
  // run there (in training with a checkpoint); --resume then continues it.
  virtual bool StopRequested() { return false; }
};

struct ReconstructionSummary {
  enum class Termination { kFinished, kStopped };
  enum class Phase { kTraining, kExtraction, kViewMaps, kDone };
  Termination termination = Termination::kFinished;
  Phase stopped_in = Phase::kDone;     // where a stopped run stopped
  std::filesystem::path resumed_from;  // the checkpoint a resumed run loaded
  int start_step = 0;                  // 0, or the checkpoint's step when resumed
  int end_step = 0;                    // steps done when the run ended
  int total_steps = 0;
  std::int64_t samples = 0;  // field samples of this run's steps
  double training_seconds = 0, seconds = 0;
  double extraction_seconds = 0, view_map_seconds = 0;  // the extraction includes writing meshes
  double setup_seconds = 0;    // the model and its training views, up to the first step
  StepPhases training_phases;  // this run's steps, summed
  StepStats last_step;
  // The depth loss since the BSE term entered (none for a run too short to tell): a run
  // whose depth loss doubled is diverging, which the log and run.json say.
  std::optional<DepthLossDrift> depth_drift;
  // Filled when the run finished (not when stopped):
  std::size_t triangles = 0;
  std::size_t triangles_extracted = 0;  // before unseen components were dropped
  int components_kept = 0, components = 0;
  ExtractionStats extraction;

  std::string BriefReport() const;  // one line
};

// The dataset and the options are checked first (InputError naming the file or setting).
// config.yaml records the options once the folder is locked and a resume has loaded.
ReconstructionSummary Reconstruct(const ReconstructionOptions& options, const Dataset& dataset,
                                  const std::filesystem::path& output,
                                  ReconstructionObserver* observer = nullptr);

// The surface of the newest complete checkpoint of an opened result again, without training:
// at another extract.resolution, or only inside `region` (scene units), components no view
// sees dropped as `drop_unseen` says, kept as `keep` says with its support (scene units).
// `options` are the result's settings
// (ResultFolder::ReadSettings) with the extraction's changed; InputError naming what differs
// from the checkpoint's. In scene units.
KeptSurface ExtractFromCheckpoint(const ResultFolder& result, const ReconstructionOptions& options,
                                  const std::optional<SceneBox>& region = std::nullopt,
                                  ReconstructionSummary* summary = nullptr);

// A result folder's trained model again, for looking into it (the Python package's
// semfield.Model): the result opened (ResultFolder::Open: refused if its dataset has
// changed), the settings of its config.yaml, and the field, s and Φ of its newest complete
// checkpoint, without the optimiser's state. Its const methods may be called from several
// threads at once (the Python package calls them from any thread, without the GIL): each
// call evaluates the field with scratch buffers of its own.
class TrainedModel {
 public:
  // InputError naming the file for a folder that ResultFolder::Open refuses, or without
  // config.yaml or a complete checkpoint.
  static std::unique_ptr<TrainedModel> Load(const std::filesystem::path& output);
  ~TrainedModel();

  const Dataset& dataset() const { return result_.dataset(); }
  const ReconstructionOptions& options() const { return options_; }
  const Model& model() const { return *model_; }
  int step() const { return step_; }  // the checkpoint's

  // f and ∇f at points in scene units (rows of x, y, z), in scene units.
  void EvaluateSdf(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& points,
                   Eigen::VectorXd* values,
                   Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>* gradients) const;
  // A view's maps (the 1-based view, as the files number them) at every `stride`-th pixel,
  // as the run writes them (Model::RenderViewMaps, cast onto or composited near the
  // extracted surface), the surface extracted at the run's resolution on the first call.
  ViewMaps RenderView(int view, int stride) const;
  // The zero level set at `resolution` (the run's own if 0), inside `region` (scene units)
  // if given, components no view sees dropped as the run did; scene units.
  TriangleMesh ExtractMesh(int resolution, const std::optional<SceneBox>& region) const;

 private:
  explicit TrainedModel(ResultFolder result) : result_(std::move(result)) {}
  ResultFolder result_;
  ReconstructionOptions options_;
  std::unique_ptr<Model> model_;
  int step_ = 0;
  // RenderView's surface (training coordinates), extracted once by the first call.
  mutable std::once_flag surface_once_;
  mutable std::unique_ptr<RayCaster> surface_;
};

}  // namespace semfield
