// `semfield coarse DATASET -o OUT`: coarse geometry from the dataset's own images (a dataset
// with cameras only, as `semfield import` writes it, or any other): OUT is the dataset with
// every view's depth_map and conf_map, the estimated segment azimuths in scene.yaml, and
// coarse/ (the fused mesh, coarse.json with what each stage found and took).
#include <chrono>
#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "semfield/coarse/coarse_geometry.h"
#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/output_folder.h"
#include "stages.h"

namespace semfield::cli {
namespace {

namespace fs = std::filesystem;

struct CoarseArgs {
  std::string dataset, output;
  bool overwrite = false, keep_azimuths = false;
  CoarseOptions options;
};

nlohmann::json ReportJson(const CoarseReport& r, const CoarseOptions& o) {
  nlohmann::json j;
  j["format"] = "semfield-coarse/1";
  j["tracks"] = r.tracks;
  j["track_rms_px"] = r.track_rms_px;
  j["view_pairs"] = {{"compared", r.pairs}, {"matched", r.matched_pairs}};
  j["mesh_triangles"] = r.mesh_triangles;
  if (r.poses) {
    nlohmann::json p = {{"reference_view", r.poses->reference + 1},
                        {"observations", r.poses->observations},
                        {"outliers", r.poses->outliers},
                        {"rms_before_px", r.poses->rms_before_px},
                        {"rms_after_px", r.poses->rms_after_px},
                        {"converged", r.poses->converged}};
    for (const ViewCorrection& c : r.poses->views)
      p["views"].push_back({{"rotation_deg",
                             {c.rotation.x() * 180 / M_PI, c.rotation.y() * 180 / M_PI,
                              c.rotation.z() * 180 / M_PI}},
                            {"drift", {c.drift.x(), c.drift.y()}},
                            {"rms_before_px", c.rms_before_px},
                            {"rms_after_px", c.rms_after_px},
                            {"observations", c.observations},
                            {"refined", c.refined},
                            {"linked", c.linked}});
    j["pose_refinement"] = p;
  }
  j["settings"] = {
      {"stereo",
       {{"neighbours", o.stereo.neighbours},
        {"max_neighbour_angle_deg", o.stereo.max_neighbour_angle_deg},
        {"window", o.stereo.window},
        {"downsample", r.stereo_downsample},
        {"min_score", o.stereo.min_score}}},
      {"features", {{"max_features", o.features.max_features}, {"ratio", o.features.ratio}}}};
  for (const CoarseViewReport& v : r.views)
    j["views"].push_back({{"view", v.index},
                          {"keypoints", v.keypoints},
                          {"neighbours", v.neighbours},
                          {"planes", v.planes},
                          {"stereo_coverage", v.stereo_coverage},
                          {"coverage", v.coverage}});
  if (r.azimuths) {
    nlohmann::json a;
    for (const SegmentFit& s : r.azimuths->segments)
      a["segments"].push_back({{"azimuth_deg", s.azimuth_deg},
                               {"sigma_deg", s.sigma_deg},
                               {"c", s.c},
                               {"d", s.d},
                               {"e", s.e},
                               {"residual_rms", s.residual_rms},
                               {"samples", s.samples}});
    a["determined"] = r.azimuths->Determined();
    if (r.azimuths->Determined()) {
      a["estimate_deg"] = r.azimuths->AzimuthsDeg();
      a["estimate_sigma_deg"] = r.azimuths->SigmasDeg();
    }
    a["layout"] = {
        {"offset_deg", r.azimuths->layout_offset_deg},
        {"sigma_deg", r.azimuths->layout_sigma_deg},
        {"handedness", r.azimuths->layout_handedness > 0 ? "counter-clockwise" : "clockwise"},
        {"max_deviation_deg", r.azimuths->layout_max_deviation_deg}};
    j["segment_azimuths"] = a;
  }
  j["seconds"] = {{"features", r.seconds_features},
                  {"stereo", r.seconds_stereo},
                  {"fusion", r.seconds_fusion},
                  {"azimuths", r.seconds_azimuths}};
  return j;
}

}  // namespace

void CoarseDatasetInto(const std::string& input, const std::string& output,
                       const CoarseOptions& options, bool overwrite) {
  const auto started = std::chrono::steady_clock::now();
  options.Check();
  Dataset dataset = ReadDataset(input);
  if (dataset.manifest.truth)
    dataset.manifest.truth = fs::absolute(dataset.root / *dataset.manifest.truth).string();
  if (fs::exists(output) && fs::equivalent(output, input))
    ThrowSettingError("--output", "must be another folder than the dataset it reads");
  OutputFolder out(output, "coarse");
  out.StartFresh({"scene.yaml", "camera", "Q1", "Q2", "Q3", "Q4", "SE", "coarse"}, overwrite);
  TriangleMesh mesh;
  const CoarseReport report = BuildCoarseGeometry(dataset, options, &mesh);
  WriteDataset(dataset, output);
  WriteMesh(fs::path(output) / "coarse" / "mesh.ply", mesh);
  nlohmann::json j = ReportJson(report, options);
  j["dataset"] = fs::absolute(input).string();
  j["seconds"]["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  WriteTextAtomically(fs::path(output) / "coarse" / "coarse.json", j.dump(2) + "\n");
  spdlog::info("wrote {}: {} views with coarse depth, {:.0f} s (coarse/coarse.json)", output,
               dataset.views.size(), j["seconds"]["total"].get<double>());
}

void AddCoarseOptions(CLI::App* cmd, CoarseOptions& options) {
  cmd->add_flag("--keep-poses{false}", options.refine_poses,
                "Keep the cameras as they are (else the drift and the rotation about the beam are "
                "refined by bundle adjustment)");
  cmd->add_flag("--refine-tilts", options.poses.out_of_plane,
                "Also refine the rotations out of the image plane (the stage's tilts)");
  StereoOptions& s = options.stereo;
  cmd->add_option("--neighbours", s.neighbours, "Views compared with each view")
      ->capture_default_str();
  cmd->add_option("--window", s.window, "ZNCC window, pixels (odd)")->capture_default_str();
  cmd->add_option("--downsample", s.downsample,
                  "Stereo on images reduced 1, 2 or 4 times (0: automatic, at least 512 px wide)")
      ->capture_default_str();
  cmd->add_option("--max-neighbour-angle", s.max_neighbour_angle_deg,
                  "Largest angle between compared views, degrees")
      ->capture_default_str();
}

Command AddCoarseCommand(CLI::App& app) {
  auto args = std::make_shared<CoarseArgs>();
  CLI::App* cmd = app.add_subcommand(
      "coarse",
      "Coarse depth and segment azimuths from a dataset's own images (multi-view stereo)");
  cmd->add_option("dataset", args->dataset, "Dataset folder (cameras and images)")->required();
  cmd->add_option("-o,--output", args->output, "Dataset folder to write")->required();
  cmd->add_flag("--overwrite", args->overwrite,
                "Replace what another command or the user left in the folder");
  cmd->add_flag("--keep-azimuths", args->keep_azimuths,
                "Keep the dataset's segment azimuths (else estimated, unless user-given)");
  AddCoarseOptions(cmd, args->options);
  return {cmd, [args] {
            args->options.estimate_azimuths = !args->keep_azimuths;
            CoarseDatasetInto(args->dataset, args->output, args->options, args->overwrite);
            return 0;
          }};
}

}  // namespace semfield::cli
