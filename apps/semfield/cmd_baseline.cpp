// `semfield baseline tsdf|photometric DATASET -o OUT`: the two non-neural baselines of
// SPEC §11, written as a result folder that `semfield eval OUT --truth DATASET` scores like a
// reconstruction (mesh.ply, mesh_um.ply, and baseline.json with the settings and timings).
#include <chrono>
#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "semfield/baseline/photometric_stereo.h"
#include "semfield/baseline/tsdf_fusion.h"
#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/dataset_fingerprint.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/output_folder.h"
#include "semfield/mesh/mesh_ops.h"
#include "semfield/pipeline/reconstruction_outputs.h"

namespace semfield::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

struct BaselineArgs {
  std::string dataset, output;
  bool overwrite = false;
  TsdfOptions tsdf;
  PhotometricStereoOptions photometric;
};

// The meshes (WriteMeshes: scene units, and µm when the manifest gives the scale) and
// baseline.json; returns the seconds spent writing.
double WriteResult(const fs::path& out, bool overwrite, const Dataset& dataset,
                   const TriangleMesh& mesh, nlohmann::json report, Clock::time_point started) {
  const auto start = Clock::now();
  OutputFolder folder(out, "baseline");
  // metrics.json: `semfield eval`'s score of the folder, stale after a new run.
  folder.StartFresh({"mesh.ply", "mesh.obj", "mesh_um.ply", "mesh_um.obj", "mesh_um.stl",
                     "baseline.json", "metrics.json", "dataset.json"},
                    overwrite);
  WriteDatasetRecord(dataset, out);
  WriteMeshes(mesh, dataset.manifest.um_per_unit, out);
  report["dataset"] = fs::absolute(dataset.root).string();
  report["mesh"] = {
      {"vertices", mesh.vertices.size()},
      {"triangles", mesh.triangles.size()},
      {"units", "scene units (mesh.ply, mesh.obj); µm (mesh_um.ply, .obj, .stl)"},
      {"um_per_unit", dataset.manifest.um_per_unit ? nlohmann::json(*dataset.manifest.um_per_unit)
                                                   : nlohmann::json(nullptr)}};
  const double writing = Seconds(start);
  report["seconds"]["writing"] = writing;
  report["seconds"]["total"] = Seconds(started);
  WriteTextAtomically(out / "baseline.json", report.dump(2) + "\n");
  return writing;
}

int RunTsdf(const BaselineArgs& args) {
  const auto started = Clock::now();
  args.tsdf.Check("tsdf.");
  const Dataset dataset = ReadDataset(args.dataset);
  const double reading = Seconds(started);
  TsdfStats stats;
  const TriangleMesh mesh = FuseDatasetDepth(dataset, args.tsdf, &stats);
  if (mesh.Empty())
    throw InputError(args.dataset + ": the fused coarse depth has no surface inside the scene box");
  nlohmann::json report = {
      {"method", "tsdf"},
      {"description", "coarse depth maps fused into a truncated signed distance volume (SPEC §11)"},
      {"settings",
       {{"voxel_size", args.tsdf.voxel_size},
        {"truncation_voxels", args.tsdf.truncation},
        {"voxel_size_used", stats.voxel_size},
        {"truncation_distance", stats.truncation_distance}}},
      {"views", dataset.views.size()},
      {"grid_voxels", {stats.voxels.x(), stats.voxels.y(), stats.voxels.z()}},
      {"active_blocks", stats.active_blocks},
      {"known_voxels", stats.known_voxels},
      {"dropped_triangles", stats.dropped_triangles},
      {"seconds",
       {{"reading", reading},
        {"activation", stats.seconds_activation},
        {"fusion", stats.seconds_fusion},
        {"meshing", stats.seconds_meshing}}}};
  WriteResult(args.output, args.overwrite, dataset, mesh, report, started);
  spdlog::info(
      "TSDF of {} views: voxel {:.4g} scene units, band ±{:.4g}; {} blocks of 8³ fused; {} "
      "triangles; {:.2f} s; wrote {}",
      dataset.views.size(), stats.voxel_size, stats.truncation_distance, stats.active_blocks,
      mesh.triangles.size(), Seconds(started), args.output);
  return 0;
}

int RunPhotometric(const BaselineArgs& args) {
  const auto started = Clock::now();
  args.photometric.Check("photometric.");
  const Dataset dataset = ReadDataset(args.dataset);
  const double reading = Seconds(started);
  const PhotometricStereoResult r = PhotometricStereo(dataset, args.photometric);
  nlohmann::json report = {
      {"method", "photometric"},
      {"description",
       "single-view BSE photometric stereo integrated with Frankot-Chellappa (SPEC §11)"},
      {"settings",
       {{"view", args.photometric.view},
        {"min_signal", args.photometric.min_signal},
        {"max_slope", args.photometric.max_slope}}},
      {"view", r.view},
      {"segments", dataset.SegmentCount()},
      {"gain", r.gain},
      {"pixel_size", {r.pixel_size_x, r.pixel_size_y}},
      {"reference_depth", r.reference_depth},
      {"pixels", r.pixels},
      {"signal_pixels", r.signal_pixels},
      {"mesh_pixels", r.mesh_pixels},
      {"seconds",
       {{"reading", reading},
        {"slopes", r.seconds_slopes},
        {"integration", r.seconds_integration},
        {"meshing", r.seconds_meshing}}}};
  WriteResult(args.output, args.overwrite, dataset, r.mesh, report, started);
  spdlog::info(
      "photometric stereo on view {} ({} segments, gain {:.3f}): {} of {} pixels meshed, {} "
      "triangles; {:.2f} s; wrote {}",
      r.view, dataset.SegmentCount(), r.gain, r.mesh_pixels, r.pixels, r.mesh.triangles.size(),
      Seconds(started), args.output);
  return 0;
}

}  // namespace

Command AddBaselineCommand(CLI::App& app) {
  auto args = std::make_shared<BaselineArgs>();
  CLI::App* cmd =
      app.add_subcommand("baseline", "Non-neural baselines of SPEC §11, scored by `semfield eval`");
  cmd->require_subcommand(1);

  CLI::App* tsdf = cmd->add_subcommand(
      "tsdf", "Coarse geometry alone: the depth maps fused into a TSDF and meshed");
  tsdf->add_option("dataset", args->dataset, "Dataset folder")->required();
  tsdf->add_option("-o,--output", args->output, "Output folder")->required();
  tsdf->add_flag("--overwrite", args->overwrite, "Replace another command's outputs there");
  tsdf->add_option("--voxel-size", args->tsdf.voxel_size,
                   "Voxel edge, scene units (0: max(scene box / 512, pixel footprint))")
      ->capture_default_str();
  tsdf->add_option("--truncation", args->tsdf.truncation, "Truncation band half-width, voxels")
      ->capture_default_str();

  CLI::App* photometric = cmd->add_subcommand(
      "photometric", "Single-view BSE photometric stereo with Frankot-Chellappa integration");
  photometric->add_option("dataset", args->dataset, "Dataset folder")->required();
  photometric->add_option("-o,--output", args->output, "Output folder")->required();
  photometric->add_flag("--overwrite", args->overwrite, "Replace another command's outputs there");
  photometric->add_option("--view", args->photometric.view, "1-based view (0: the top view)")
      ->capture_default_str();
  photometric
      ->add_option("--min-signal", args->photometric.min_signal,
                   "Mean segment intensity (0..1) below which a pixel is dropped")
      ->capture_default_str();
  photometric
      ->add_option("--max-slope", args->photometric.max_slope,
                   "Longest slope kept (tan of the largest tilt)")
      ->capture_default_str();

  return {cmd, [args, tsdf] { return tsdf->parsed() ? RunTsdf(*args) : RunPhotometric(*args); }};
}

}  // namespace semfield::cli
