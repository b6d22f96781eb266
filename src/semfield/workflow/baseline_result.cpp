#include "semfield/workflow/baseline_result.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/core/stopwatch.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/output_folder.h"
#include "semfield/pipeline/reconstruction_outputs.h"
#include "semfield/pipeline/result_folder.h"

namespace semfield {

namespace fs = std::filesystem;

void BaselineOptions::Check() const {
  if (method == BaselineMethod::kTsdf)
    tsdf.Check("tsdf.");
  else
    photometric.Check("photometric.");
}

nlohmann::json BaselineSummary::ToJson() const {
  nlohmann::json j;
  if (tsdf) {
    const TsdfStats& stats = *tsdf;
    j = {{"method", "tsdf"},
         {"description",
          "coarse depth maps fused into a truncated signed distance volume (SPEC §11)"},
         {"settings",
          {{"voxel_size", options.tsdf.voxel_size},
           {"truncation_voxels", options.tsdf.truncation},
           {"voxel_size_used", stats.voxel_size},
           {"truncation_distance", stats.truncation_distance}}},
         {"views", views},
         {"grid_voxels", {stats.voxels.x(), stats.voxels.y(), stats.voxels.z()}},
         {"active_blocks", stats.active_blocks},
         {"known_voxels", stats.known_voxels},
         {"dropped_triangles", stats.dropped_triangles},
         {"seconds",
          {{"activation", stats.seconds_activation},
           {"fusion", stats.seconds_fusion},
           {"meshing", stats.seconds_meshing}}}};
  } else if (photometric) {
    const PhotometricStereoResult& r = *photometric;
    j = {{"method", "photometric"},
         {"description",
          "single-view BSE photometric stereo integrated with Frankot-Chellappa (SPEC §11)"},
         {"settings",
          {{"view", options.photometric.view},
           {"min_signal", options.photometric.min_signal},
           {"max_slope", options.photometric.max_slope}}},
         {"view", r.view},
         {"segments", segments},
         {"gain", r.gain},
         {"pixel_size", {r.pixel_size_x, r.pixel_size_y}},
         {"reference_depth", r.reference_depth},
         {"anchor", r.anchored_to_coarse_depth
                        ? "the view's coarse depth"
                        : "the eucentric point (the view has no coarse depth)"},
         {"pixels", r.pixels},
         {"signal_pixels", r.signal_pixels},
         {"mesh_pixels", r.mesh_pixels},
         {"seconds",
          {{"slopes", r.seconds_slopes},
           {"integration", r.seconds_integration},
           {"meshing", r.seconds_meshing}}}};
  }
  j["seconds"]["reading"] = seconds_reading;
  j["seconds"]["writing"] = seconds_writing;
  j["seconds"]["total"] = seconds;
  j["dataset"] = dataset.string();
  j["mesh"] = {
      {"vertices", vertices},
      {"triangles", triangles},
      {"units", "scene units (mesh.ply, mesh.obj); µm (mesh_um.ply, .obj, .stl)"},
      {"um_per_unit", um_per_unit ? nlohmann::json(*um_per_unit) : nlohmann::json(nullptr)}};
  return j;
}

std::string BaselineSummary::BriefReport() const {
  if (tsdf)
    return fmt::format(
        "TSDF of {} views: voxel {:.4g} scene units, band ±{:.4g}; {} blocks of 8³ fused; {} "
        "triangles; {:.2f} s; wrote {}",
        views, tsdf->voxel_size, tsdf->truncation_distance, tsdf->active_blocks, triangles, seconds,
        output.string());
  return fmt::format(
      "photometric stereo on view {} ({} segments, gain {:.3f}): {} of {} pixels meshed, {} "
      "triangles; {:.2f} s; wrote {}",
      photometric->view, segments, photometric->gain, photometric->mesh_pixels, photometric->pixels,
      triangles, seconds, output.string());
}

BaselineSummary RunBaseline(const fs::path& dataset_path, const fs::path& output,
                            const BaselineOptions& options) {
  const Stopwatch clock;
  options.Check();
  CheckInputOutside(dataset_path, output, ResultFolder::BaselineOutputs(), "the dataset it reads");
  const Dataset dataset = ReadDataset(dataset_path);
  BaselineSummary summary;
  summary.options = options;
  summary.dataset = fs::absolute(dataset.root);
  summary.output = fs::absolute(output);
  summary.views = static_cast<int>(dataset.views.size());
  summary.segments = dataset.SegmentCount();
  summary.um_per_unit = dataset.manifest.um_per_unit;
  summary.seconds_reading = clock.Seconds();
  TriangleMesh mesh;
  if (options.method == BaselineMethod::kTsdf) {
    TsdfStats stats;
    mesh = FuseDatasetDepth(dataset, options.tsdf, &stats);
    if (mesh.Empty())
      ThrowFileError(dataset_path, "the fused coarse depth has no surface inside the scene box");
    summary.tsdf = stats;
  } else {
    PhotometricStereoResult r = PhotometricStereo(dataset, options.photometric);
    mesh = std::move(r.mesh);
    r.mesh = {};
    summary.photometric = std::move(r);
  }
  summary.vertices = mesh.vertices.size();
  summary.triangles = mesh.triangles.size();

  const Stopwatch writing;
  OutputFolder folder(output, "baseline");
  const ResultFolder result(folder.StartStaged(ResultFolder::BaselineOutputs(), options.overwrite));
  result.WriteDatasetRecord(dataset);
  WriteMeshes(mesh, dataset.manifest.um_per_unit, result.path());
  summary.seconds_writing = writing.Seconds();
  summary.seconds = clock.Seconds();
  WriteTextAtomically(result.baseline_record(), summary.ToJson().dump(2) + "\n");
  folder.Commit();
  return summary;
}

}  // namespace semfield
