#include "semfield/pipeline/reconstruct.h"

#include <algorithm>
#include <functional>
#include <future>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/core/stopwatch.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/io/output_folder.h"
#include "semfield/mesh/mesh_ops.h"
#include "semfield/pipeline/reconstruction_outputs.h"
#include "semfield/pipeline/settings.h"
#include "semfield/train/training_views.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

bool StopRequested(ReconstructionObserver* observer) {
  return observer && observer->StopRequested();
}

// Training until done or stopped; checkpoints on the way and at the end.
void Train(const ReconstructionOptions& options, Trainer& trainer, const ResultFolder& output,
           LossHistory& history, ReconstructionObserver* observer, ReconstructionSummary& summary) {
  const Stopwatch start;
  const int total = options.training.steps;
  DepthLossWatch watch(options.training.bse_start_step);
  if (summary.start_step > 0) watch.AddHistory(ReadLossHistory(output.loss_history()));
  bool warned = false;
  while (!trainer.Done()) {
    const StepStats s = trainer.Step();
    summary.samples += s.samples;
    summary.training_phases += s.phases;
    summary.last_step = s;
    history.Append(s);
    watch.Add(s.step, s.depth, s.bse);
    const int done = trainer.step() - summary.start_step;
    if (trainer.step() % options.log_every == 0 || trainer.Done()) {
      if (const auto drift = watch.Drift(); drift && drift->Diverging() && !warned) {
        spdlog::warn("diverging: {}: the BSE term is pulling the surface off the coarse depth",
                     drift->Describe());
        warned = true;
      }
      history.Flush();
      const double elapsed = start.Seconds();
      if (observer)
        observer->OnProgress({.step = trainer.step(),
                              .total_steps = total,
                              .last = &s,
                              .elapsed_seconds = elapsed,
                              .eta_seconds = elapsed / done * (total - trainer.step()),
                              .samples_per_second = summary.samples / elapsed});
    }
    const bool stop = StopRequested(observer);
    if (stop || (options.checkpoint_every > 0 && trainer.step() % options.checkpoint_every == 0))
      output.SaveCheckpoint(trainer);
    if (stop) {
      history.Flush();
      summary.termination = ReconstructionSummary::Termination::kStopped;
      break;
    }
  }
  summary.end_step = trainer.step();
  summary.training_seconds = start.Seconds();
  summary.depth_drift = watch.Drift();
  if (summary.depth_drift && summary.depth_drift->Diverging() &&
      summary.termination == ReconstructionSummary::Termination::kFinished)
    spdlog::warn(
        "the training ended diverging: {}. The mesh may be an envelope around the specimen; "
        "run.json records it (depth_loss)",
        summary.depth_drift->Describe());
}

// The zero level set inside `box` (training coordinates; the training box by default), in
// training coordinates, without the components no view sees.
TriangleMesh ExtractMesh(const ReconstructionOptions& options, const Model& model,
                         ReconstructionSummary& summary, const SceneBox* box = nullptr) {
  const TrainingScene& scene = model.scene();
  spdlog::info("extracting the surface ({}³ fine grid)", options.extract.resolution);
  TriangleMesh mesh = ExtractSurface(model.Sdf(), box ? *box : scene.training_box, options.extract,
                                     &summary.extraction);
  if (mesh.Empty())
    throw InputError("the reconstructed field has no zero level set inside the scene box");
  summary.triangles_extracted = mesh.triangles.size();
  if (options.drop_unseen) {
    const RayCaster surface(mesh, false);
    mesh = KeepComponents(mesh, TrianglesSeen(scene, surface, 2), &summary.components_kept,
                          &summary.components);
    spdlog::info("kept the {} of {} surface components that a view sees ({} of {} triangles)",
                 summary.components_kept, summary.components, mesh.triangles.size(),
                 summary.triangles_extracted);
    if (mesh.Empty()) throw InputError("no view sees the reconstructed surface");
  }
  summary.triangles = mesh.triangles.size();
  return mesh;
}

void LogSupport(const KeptSurface& kept, SurfaceKeep keep) {
  const SurfaceSupport& s = kept.support;
  const double area = s.supported_area + s.unsupported_area;
  if (keep == SurfaceKeep::kSupported)
    spdlog::info("kept the surface the views support: {} triangles, {:.4g} scene units²",
                 kept.mesh.triangles.size(), s.supported_area);
  else
    spdlog::info(
        "the views support {:.1f} % of the surface ({} of {} vertices seen first within the BSE "
        "range); mesh.ply marks each vertex (support, incidence_deg, supported)",
        area > 0 ? 100 * s.supported_area / area : 0.0, s.SupportedVertices(), s.views.size());
}

// The training box, within `region` (scene units) if given.
SceneBox TrainingRegion(const TrainingScene& scene, const std::optional<SceneBox>& region) {
  SceneBox box = scene.training_box;
  if (region) {
    const SceneBox r = scene.frame.ToTraining(*region);
    box.lo = box.lo.cwiseMax(r.lo);
    box.hi = box.hi.cwiseMin(r.hi);
    if (!(box.lo.array() < box.hi.array()).all())
      ThrowSettingError("region", "does not overlap the reconstruction's scene box");
  }
  return box;
}

// Every view's maps, each compressed and written while the next one renders. `surface`: the
// extracted mesh in training coordinates. False if stopped after a view.
bool WriteAllViewMaps(const ReconstructionOptions& options, const Trainer& trainer,
                      const RayCaster& surface, const ResultFolder& result,
                      ReconstructionObserver* observer) {
  const Model& model = trainer.model();
  const ViewMapOptions map_options{.stride = options.view_map_stride,
                                   .shadow_mask = options.training.shadow_mask,
                                   .shadow_alpha = trainer.weights().shadow_alpha};
  const std::size_t views = model.scene().views.size();
  std::future<void> writing;
  for (std::size_t v = 0; v < views; ++v) {
    ViewMaps maps = model.RenderViewMaps(static_cast<int>(v), map_options, &surface);
    if (writing.valid()) writing.get();
    writing = std::async(std::launch::async,
                         [&result, maps = std::move(maps)] { WriteViewMaps(maps, result); });
    spdlog::info("view maps {}/{}", v + 1, views);
    if (v + 1 < views && StopRequested(observer)) {
      writing.get();
      return false;
    }
  }
  if (writing.valid()) writing.get();
  return true;
}

// Readies the locked folder for the run (docs/reliability.md).
void PrepareOutputFolder(const ReconstructionOptions& options, const ResultFolder& result,
                         OutputFolder& folder) {
  const std::vector<std::string> outputs = ResultFolder::ReconstructionOutputs();
  if (options.resume) {
    folder.Record(outputs);
    return;
  }
  if (!options.overwrite && result.HasCheckpoint())
    ThrowFileError(folder.path(),
                   "holds the checkpoint of an earlier run: continue it with resume, or start "
                   "afresh with overwrite (which removes that run's outputs)");
  folder.StartFresh(outputs, options.overwrite);
}

// The newest of the result's complete checkpoints that `load` takes; older ones when a newer
// one is damaged, saying so. A failed load spoils what it loaded into: `reset` rebuilds it
// before the next try. `verb` ("resume", "load") names the purpose in the messages.
fs::path LoadNewestCheckpoint(const ResultFolder& result,
                              const std::function<void(const fs::path&)>& load,
                              const std::function<void()>& reset, std::string_view verb) {
  const std::vector<fs::path> candidates = result.CheckpointsNewestFirst();
  if (candidates.empty())
    ThrowFileError(result.path(), fmt::format("holds no complete checkpoint to {}", verb));
  std::string failures;
  for (const fs::path& candidate : candidates) {
    try {
      load(candidate);
      if (!failures.empty())
        spdlog::warn("using the older checkpoint {}: {}", candidate.string(), failures);
      return candidate;
    } catch (const InputError& e) {
      failures += std::string(failures.empty() ? "" : "; ") + e.what();
      reset();
    }
  }
  throw InputError(fmt::format("cannot {}: {}", verb, failures));
}

fs::path ResumeNewest(const Dataset& dataset, const ReconstructionOptions& options,
                      const ResultFolder& output, std::unique_ptr<Model>& model,
                      std::unique_ptr<Trainer>& trainer) {
  return LoadNewestCheckpoint(
      output, [&](const fs::path& checkpoint) { trainer->LoadCheckpoint(checkpoint); },
      [&] {
        model = std::make_unique<Model>(dataset, options.training);
        trainer = std::make_unique<Trainer>(*model, options.training);
      },
      "resume");
}

// The model of the result's newest checkpoint that loads, without the optimiser's state;
// `step` receives the checkpoint's step.
std::unique_ptr<Model> LoadNewestModel(const ResultFolder& result, const TrainingOptions& training,
                                       int& step) {
  auto model = std::make_unique<Model>(result.dataset(), training);
  const fs::path checkpoint = LoadNewestCheckpoint(
      result,
      [&](const fs::path& checkpoint) { step = LoadTrainedModel(checkpoint, training, *model); },
      [&] { model = std::make_unique<Model>(result.dataset(), training); }, "load");
  spdlog::info("the field of {} at step {}", checkpoint.string(), step);
  return model;
}

}  // namespace

void ReconstructionOptions::Check() const {
  training.Check();
  extract.Check("extract.");
  if (checkpoint_every < 0 || checkpoint_every > 10000000)
    ThrowSettingError("train.", "checkpoint_every", "must be in [0, 10000000]");
  if (log_every < 1 || log_every > 10000000)
    ThrowSettingError("train.", "log_every", "must be in [1, 10000000]");
  if (view_map_stride < 0 || view_map_stride > 1024)
    ThrowSettingError("output.", "view_map_stride", "must be in [0, 1024]");
  if (resume && overwrite)
    throw InputError("resume and overwrite exclude each other (continue the run, or start afresh)");
}

std::string ReconstructionSummary::BriefReport() const {
  if (termination == Termination::kStopped)
    return fmt::format("stopped at step {} of {} ({})", end_step, total_steps,
                       stopped_in == Phase::kTraining     ? "checkpoint saved"
                       : stopped_in == Phase::kExtraction ? "after the extraction"
                                                          : "during the view maps");
  if (end_step == start_step)  // resumed from a finished checkpoint: no step to report a loss of
    return fmt::format(
        "{} steps (none in this run: the checkpoint was complete), {:.0f} s in all; "
        "mesh of {} triangles",
        end_step, seconds, triangles);
  const std::string diverging =
      depth_drift && depth_drift->Diverging()
          ? fmt::format("; DIVERGING: the depth loss ×{:.1f} since step {}",
                        depth_drift->now / depth_drift->settled, depth_drift->settled_step)
          : "";
  return fmt::format(
      "{} steps ({} in this run) in {:.0f} s of training, {:.0f} s in all; final loss {:.4f}; "
      "mesh of {} triangles{}",
      end_step, end_step - start_step, training_seconds, seconds, last_step.loss, triangles,
      diverging);
}

MemoryEstimate EstimateReconstructionMemory(const ReconstructionOptions& options,
                                            const Dataset& dataset) {
  options.Check();
  if (!dataset.HasBse())
    ThrowFileError(dataset.root,
                   "has no BSE segment images (an SE-only acquisition): NFH-SEM's photometric "
                   "refinement needs them. Its surface is the SE images' stereo: `semfield run` "
                   "makes it a result, as does `semfield baseline tsdf` on the coarse dataset");
  MemoryEstimate estimate = EstimateTrainingMemory(options.training, dataset);
  estimate.Add(EstimateExtractionMemory(options.extract, "extract."));
  estimate.Add(EstimateViewMapMemory(options.training, dataset, options.view_map_stride));
  return estimate;
}

ReconstructionEstimate EstimateReconstruction(const ReconstructionOptions& options,
                                              const Dataset& dataset, int calibration_steps) {
  if (calibration_steps < 1 || calibration_steps > 1000)
    ThrowSettingError("calibration_steps", "must be in [1, 1000]");
  ReconstructionEstimate estimate;
  estimate.memory = EstimateReconstructionMemory(options, dataset);
  estimate.memory.CheckFits(AvailableMemoryBytes(), "this reconstruction");
  estimate.steps = options.training.steps;
  const Stopwatch setup;
  Model model(dataset, options.training);
  Trainer trainer(model, options.training);
  estimate.setup_seconds = setup.Seconds();
  constexpr int kWarmUp = 3;
  for (int k = 0; k < kWarmUp; ++k) trainer.Step();
  const Stopwatch steps;
  for (int k = 0; k < calibration_steps; ++k) trainer.Step();
  estimate.measured_steps = calibration_steps;
  estimate.seconds_per_step = steps.Seconds() / calibration_steps;
  estimate.peak_rss_bytes = static_cast<double>(PeakResidentBytes());
  return estimate;
}

ReconstructionSummary Reconstruct(const ReconstructionOptions& options, const Dataset& dataset,
                                  const fs::path& output, ReconstructionObserver* observer) {
  const Stopwatch start;
  options.Check();
  const MemoryEstimate memory = EstimateReconstructionMemory(options, dataset);
  const std::int64_t available = AvailableMemoryBytes();
  memory.CheckFits(available, "this reconstruction");
  spdlog::info("memory: an estimated {} at most, {} available", GiB(memory.TotalBytes()),
               GiB(static_cast<double>(available)));
  CheckInputOutside(dataset.root, output, ResultFolder::ReconstructionOutputs(),
                    "the dataset it reads");
  const ResultFolder result(output);
  OutputFolder folder(output, "reconstruct");
  PrepareOutputFolder(options, result, folder);
  auto model = std::make_unique<Model>(dataset, options.training);
  auto trainer = std::make_unique<Trainer>(*model, options.training);
  ReconstructionSummary summary;
  if (options.resume) {
    summary.resumed_from = ResumeNewest(dataset, options, result, model, trainer);
    spdlog::info("resumed from {} at step {}", summary.resumed_from.string(), trainer->step());
  }
  ReconstructionOptions recorded = options;  // with the loss weights the run resolved
  recorded.training.weights = options.training.WeightsFor(dataset.manifest.specimen);
  result.WriteSettings(recorded);
  result.WriteDatasetRecord(dataset);
  summary.start_step = trainer->step();
  summary.end_step = trainer->step();
  summary.total_steps = options.training.steps;
  LossHistory history(result.loss_history(), trainer->step());
  const TrainingScene& scene = model->scene();
  spdlog::info(
      "{} views of {}x{} px, {} segments; scene box [{:.4g} {:.4g} {:.4g}]–[{:.4g} {:.4g} {:.4g}]; "
      "{} steps",
      scene.views.size(), scene.width, scene.height, dataset.SegmentCount(), scene.scene_box.lo.x(),
      scene.scene_box.lo.y(), scene.scene_box.lo.z(), scene.scene_box.hi.x(),
      scene.scene_box.hi.y(), scene.scene_box.hi.z(), options.training.steps);
  spdlog::info(
      "march step {:.4g} training units, {:.2g} pixels at the scene box's centre",
      model->march_step(),
      model->march_step() / (PixelFootprint(dataset, scene.scene_box) * scene.frame.scale));
  if (options.training.predicted_shadows.enabled && dataset.views.front().HasBse())
    spdlog::info("shadows predicted from the coarse depth: {:.1f} % of the (pixel, segment) pairs",
                 100 * PredictedShadowFraction(scene, dataset.SegmentCount()));
  if (scene.depth_outside_box > 0)
    spdlog::info(
        "{} of {} coarse depth pixels lie outside the scene box (the substrate beyond the views' "
        "common field, or outliers): no depth targets there",
        scene.depth_outside_box, scene.depth_targets);

  auto stopped = [&](ReconstructionSummary::Phase phase) {
    summary.termination = ReconstructionSummary::Termination::kStopped;
    summary.stopped_in = phase;
    summary.seconds = start.Seconds();
    return summary;
  };
  summary.setup_seconds = start.Seconds();
  Train(options, *trainer, result, history, observer, summary);
  if (summary.termination == ReconstructionSummary::Termination::kStopped)
    return stopped(ReconstructionSummary::Phase::kTraining);
  result.SaveCheckpoint(*trainer);

  const Stopwatch extraction_start;
  TriangleMesh mesh = ExtractMesh(options, *model, summary);
  if (StopRequested(observer)) return stopped(ReconstructionSummary::Phase::kExtraction);
  // The view maps at full image size are cast against the surface (training coordinates).
  std::optional<RayCaster> surface;
  if (options.view_map_stride > 0) surface.emplace(mesh, false);
  TransformVertices(mesh, 1.0 / scene.frame.scale, scene.frame.centre);
  const KeptSurface kept = KeepSurface(std::move(mesh), dataset, options.keep);
  LogSupport(kept, options.keep);
  summary.triangles = kept.mesh.triangles.size();
  WriteMeshes(kept.mesh, dataset.manifest.um_per_unit, output, SupportProperties(kept));
  spdlog::info("mesh: {} triangles; field evaluated at {} fine points of {} ({:.1f} %)",
               kept.mesh.triangles.size(), summary.extraction.fine_points,
               summary.extraction.dense_points,
               100.0 * summary.extraction.fine_points / summary.extraction.dense_points);
  WriteBseOutputs(*model, result);
  summary.extraction_seconds = extraction_start.Seconds();
  const Stopwatch maps_start;
  if (surface && !WriteAllViewMaps(options, *trainer, *surface, result, observer))
    return stopped(ReconstructionSummary::Phase::kViewMaps);
  summary.view_map_seconds = maps_start.Seconds();
  summary.seconds = start.Seconds();
  result.WriteRunRecord(summary);
  spdlog::info("wrote {}", output.string());
  return summary;
}

KeptSurface ExtractFromCheckpoint(const ResultFolder& result, const ReconstructionOptions& options,
                                  const std::optional<SceneBox>& region,
                                  ReconstructionSummary* summary) {
  options.Check();
  EstimateExtractionMemory(options.extract, "extract.")
      .CheckFits(AvailableMemoryBytes(), "this extraction");
  int step = 0;
  const std::unique_ptr<Model> model = LoadNewestModel(result, options.training, step);
  const TrainingScene& scene = model->scene();
  SceneBox box = TrainingRegion(scene, region);
  ReconstructionSummary local;
  ReconstructionSummary& s = summary ? *summary : local;
  s.start_step = s.end_step = step;
  s.total_steps = options.training.steps;
  TriangleMesh mesh = ExtractMesh(options, *model, s, &box);
  TransformVertices(mesh, 1.0 / scene.frame.scale, scene.frame.centre);
  KeptSurface kept = KeepSurface(std::move(mesh), result.dataset(), options.keep);
  LogSupport(kept, options.keep);
  s.triangles = kept.mesh.triangles.size();
  return kept;
}

std::unique_ptr<TrainedModel> TrainedModel::Load(const fs::path& output) {
  std::unique_ptr<TrainedModel> t(new TrainedModel(ResultFolder::Open(output)));
  t->options_ = t->result_.ReadSettings();
  t->options_.Check();
  t->model_ = LoadNewestModel(t->result_, t->options_.training, t->step_);
  return t;
}

TrainedModel::~TrainedModel() = default;

void TrainedModel::EvaluateSdf(
    const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& points,
    Eigen::VectorXd* values,
    Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>* gradients) const {
  const TrainingFrame& frame = model_->scene().frame;
  const Eigen::Index n = points.rows();
  std::vector<float> x(3 * n), f(n), g(gradients ? 3 * n : 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = frame.ToTraining(points.row(i).transpose());
    for (int k = 0; k < 3; ++k) x[3 * i + k] = static_cast<float>(p[k]);
  }
  FieldScratch scratch;
  model_->field().ForwardWithGradient(x.data(), n, f.data(), gradients ? g.data() : nullptr,
                                      scratch);
  // f is a distance in training units; its gradient is unitless under the uniform scaling.
  if (values) {
    values->resize(n);
    for (Eigen::Index i = 0; i < n; ++i) (*values)[i] = f[i] / frame.scale;
  }
  if (gradients) {
    gradients->resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) (*gradients)(i, k) = g[3 * i + k];
  }
}

ViewMaps TrainedModel::RenderView(int view, int stride) const {
  if (view < 1 || view > static_cast<int>(dataset().views.size()))
    ThrowSettingError("view", fmt::format("{} is not a view of the dataset (1…{})", view,
                                          dataset().views.size()));
  if (stride < 1) ThrowSettingError("stride", "must be at least 1");
  std::call_once(surface_once_, [this] {
    ReconstructionSummary summary;
    surface_ =
        std::make_unique<RayCaster>(semfield::ExtractMesh(options_, *model_, summary), false);
  });
  const ViewMapOptions map_options{
      .stride = stride,
      .shadow_mask = options_.training.shadow_mask,
      .shadow_alpha = options_.training.WeightsFor(dataset().manifest.specimen).shadow_alpha};
  return model_->RenderViewMaps(view - 1, map_options, surface_.get());
}

TriangleMesh TrainedModel::ExtractMesh(int resolution,
                                       const std::optional<SceneBox>& region) const {
  if (resolution != 0 && (resolution < 8 || resolution > 4096))
    ThrowSettingError("resolution",
                      fmt::format("{} is not in [8, 4096] (0: the run's)", resolution));
  if (region && (!region->lo.allFinite() || !region->hi.allFinite() ||
                 !(region->lo.array() < region->hi.array()).all()))
    ThrowSettingError("region", "needs finite (xmin, ymin, zmin) < (xmax, ymax, zmax)");
  ReconstructionOptions options = options_;
  if (resolution > 0) options.extract.resolution = resolution;
  options.Check();
  const TrainingScene& scene = model_->scene();
  SceneBox box = TrainingRegion(scene, region);
  ReconstructionSummary summary;
  TriangleMesh mesh = semfield::ExtractMesh(options, *model_, summary, &box);
  TransformVertices(mesh, 1.0 / scene.frame.scale, scene.frame.centre);
  return mesh;
}

}  // namespace semfield
