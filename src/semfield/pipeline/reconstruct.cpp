#include "semfield/pipeline/reconstruct.h"

#include <chrono>
#include <future>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "semfield/core/error.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/mesh/mesh_ops.h"
#include "semfield/pipeline/reconstruction_outputs.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Training until done or stopped; checkpoints on the way and at the end.
void Train(const ReconstructionOptions& options, Trainer& trainer, const fs::path& checkpoint,
           LossHistory& history, ReconstructionObserver* observer, ReconstructionSummary& summary) {
  const auto start = Clock::now();
  const int total = options.training.steps;
  while (!trainer.Done()) {
    const StepStats s = trainer.Step();
    summary.samples += s.samples;
    summary.last_step = s;
    history.Append(s);
    const int done = trainer.step() - summary.start_step;
    if (trainer.step() % options.log_every == 0 || trainer.Done()) {
      history.Flush();
      const double elapsed = SecondsSince(start);
      if (observer)
        observer->OnProgress({.step = trainer.step(),
                              .total_steps = total,
                              .last = &s,
                              .elapsed_seconds = elapsed,
                              .eta_seconds = elapsed / done * (total - trainer.step()),
                              .samples_per_second = summary.samples / elapsed});
    }
    const bool stop = observer && observer->StopRequested();
    if (stop || (options.checkpoint_every > 0 && trainer.step() % options.checkpoint_every == 0))
      trainer.SaveCheckpoint(checkpoint);
    if (stop) {
      history.Flush();
      summary.termination = ReconstructionSummary::Termination::kStopped;
      break;
    }
  }
  summary.end_step = trainer.step();
  summary.training_seconds = SecondsSince(start);
}

// The zero level set in scene units, without the components no view sees.
TriangleMesh ExtractMesh(const ReconstructionOptions& options, const Model& model,
                         ReconstructionSummary& summary) {
  const TrainingScene& scene = model.scene();
  spdlog::info("extracting the surface ({}³ fine grid)", options.extract.resolution);
  TriangleMesh mesh =
      ExtractSurface(model.Sdf(), scene.training_box, options.extract, &summary.extraction);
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

// Every view's maps, each compressed and written while the next one renders. `surface`: the
// extracted mesh in training coordinates.
void WriteAllViewMaps(const ReconstructionOptions& options, const Trainer& trainer,
                      const RayCaster& surface, const fs::path& folder) {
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
                         [&folder, maps = std::move(maps)] { WriteViewMaps(maps, folder); });
    spdlog::info("view maps {}/{}", v + 1, views);
  }
  if (writing.valid()) writing.get();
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
}

std::string ReconstructionSummary::BriefReport() const {
  if (termination == Termination::kStopped)
    return fmt::format("stopped at step {} of {} after {:.0f} s of training", end_step, total_steps,
                       training_seconds);
  return fmt::format(
      "{} steps ({} in this run) in {:.0f} s of training, {:.0f} s in all; final loss {:.4f}; "
      "mesh of {} triangles",
      end_step, end_step - start_step, training_seconds, seconds, last_step.loss, triangles);
}

ReconstructionSummary Reconstruct(const ReconstructionOptions& options, const Dataset& dataset,
                                  const fs::path& output, ReconstructionObserver* observer) {
  const auto start = Clock::now();
  options.Check();
  fs::create_directories(output);
  Model model(dataset, options.training);
  Trainer trainer(model, options.training);
  const fs::path checkpoint = output / "checkpoint";
  if (options.resume) {
    trainer.LoadCheckpoint(checkpoint);
    spdlog::info("resumed from {} at step {}", checkpoint.string(), trainer.step());
  }
  ReconstructionSummary summary;
  summary.start_step = trainer.step();
  summary.end_step = trainer.step();
  summary.total_steps = options.training.steps;
  LossHistory history(output / "loss_history.csv", trainer.step());
  const TrainingScene& scene = model.scene();
  spdlog::info(
      "{} views of {}x{} px, {} segments; scene box [{:.4g} {:.4g} {:.4g}]–[{:.4g} {:.4g} {:.4g}]; "
      "{} steps",
      scene.views.size(), scene.width, scene.height, dataset.SegmentCount(), scene.scene_box.lo.x(),
      scene.scene_box.lo.y(), scene.scene_box.lo.z(), scene.scene_box.hi.x(),
      scene.scene_box.hi.y(), scene.scene_box.hi.z(), options.training.steps);

  Train(options, trainer, checkpoint, history, observer, summary);
  if (summary.termination == ReconstructionSummary::Termination::kStopped) {
    summary.seconds = SecondsSince(start);
    return summary;
  }
  trainer.SaveCheckpoint(checkpoint);

  TriangleMesh mesh = ExtractMesh(options, model, summary);
  // The view maps at full image size are cast against the surface (training coordinates).
  std::optional<RayCaster> surface;
  if (options.view_map_stride > 0) surface.emplace(mesh, false);
  TransformVertices(mesh, 1.0 / scene.frame.scale, scene.frame.centre);
  WriteMeshes(mesh, dataset.manifest.um_per_unit, output);
  spdlog::info("mesh: {} triangles; field evaluated at {} fine points of {} ({:.1f} %)",
               mesh.triangles.size(), summary.extraction.fine_points,
               summary.extraction.dense_points,
               100.0 * summary.extraction.fine_points / summary.extraction.dense_points);
  WriteBseOutputs(model, output);
  if (surface) WriteAllViewMaps(options, trainer, *surface, output / "views");
  summary.seconds = SecondsSince(start);
  spdlog::info("wrote {}", output.string());
  return summary;
}

}  // namespace semfield
