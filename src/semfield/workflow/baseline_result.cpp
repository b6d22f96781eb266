#include "semfield/workflow/baseline_result.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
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
  if (method == BaselineMethod::kPhotometric) {
    photometric.Check("photometric.");
  } else {
    tsdf.Check("tsdf.");
    if (method == BaselineMethod::kSeShading) se_shading.Check("se_shading.");
  }
  if (!calibration.empty() && !fs::is_regular_file(calibration))
    ThrowFileError(calibration, "not found (the detector calibration, a bse_parameters.json)");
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
    if (se_shading) {
      const SeShadingStats& r = *se_shading;
      const SeShadingOptions& o = options.se_shading;
      j["method"] = "se-shading";
      j["description"] =
          "coarse depth maps fused into a truncated signed distance volume, refined by the SE "
          "images' shading across the views (docs/baselines.md)";
      j["se_shading"] = {{"settings",
                          {{"exponent", o.exponent},
                           {"max_incidence_deg", o.max_incidence_deg},
                           {"min_views", o.min_views},
                           {"prior_deg", o.prior_deg},
                           {"log_noise", o.log_noise},
                           {"detail_wavelength", o.detail_wavelength},
                           {"rounds", o.rounds},
                           {"image_blur_px", o.image_blur_px}}},
                         {"secant_exponent", r.exponent},
                         {"directional", r.directional},
                         {"view_brightness", r.view_brightness},
                         {"vertices", r.vertices},
                         {"fitted_vertices", r.fitted},
                         {"median_views", r.median_views},
                         {"rms_log_residual_mesh_normals", r.rms_log_residual_mesh},
                         {"rms_log_residual_fitted_normals", r.rms_log_residual_fitted},
                         {"median_normal_change_deg", r.median_normal_change_deg},
                         {"rms_displacement", r.rms_displacement},
                         {"seconds", r.seconds}};
    }
  } else if (photometric) {
    const PhotometricStereoResult& r = *photometric;
    const PhotometricStereoOptions& o = options.photometric;
    nlohmann::json calibration;
    if (r.self_calibration) {
      const ResponseCalibration& c = *r.self_calibration;
      calibration = {{"source", "the image and the default detector (self-calibrated)"},
                     {"gains", c.response.gains},
                     {"offset", c.offset},
                     {"ratio_d_over_e", c.ratio},
                     {"working_distance_mm", c.working_distance_mm},
                     {"samples", c.samples}};
    } else {
      calibration = {{"source", r.calibration_source}};
    }
    nlohmann::json layout = nullptr;
    if (r.layout)
      layout = {{"offset_deg", r.layout->offset_deg},
                {"handedness", r.layout->handedness > 0 ? "counter-clockwise" : "clockwise"},
                {"curl_ratio", r.layout->curl_ratio},
                {"other_handedness_curl_ratio", r.layout->other_handedness_curl_ratio},
                {"determined", r.layout->determined},
                {"resolved_with_nominal_offset_deg", r.layout->nominal_offset_deg}};
    j = {{"method", "photometric"},
         {"description",
          "single-view BSE photometric stereo through the SPEC §6 model, integrated by " +
              std::string(o.integrator == SlopeIntegrator::kPoisson
                              ? "masked least squares (Poisson)"
                              : "Frankot-Chellappa") +
              " (docs/baselines.md)"},
         {"settings",
          {{"view", o.view},
           {"min_signal", o.min_signal},
           {"max_slope", o.max_slope},
           {"max_misfit", o.max_misfit},
           {"estimate_azimuths", o.estimate_azimuths},
           {"integration", ToString(o.integrator)},
           {"form", ToString(o.form)}}},
         {"view", r.view},
         {"segments", segments},
         {"azimuths_deg", r.azimuths_deg},
         {"azimuths_from", r.azimuth_source},
         {"layout", layout},
         {"calibration", calibration},
         {"pixel_size", {r.pixel_size_x, r.pixel_size_y}},
         {"reference_depth", r.reference_depth},
         {"anchor", r.anchored_to_coarse_depth
                        ? "the view's coarse depth"
                        : "the eucentric point (the view has no coarse depth)"},
         {"pixels", r.pixels},
         {"signal_pixels", r.signal_pixels},
         {"shadowed_pixels", r.shadowed_pixels},
         {"mesh_pixels", r.mesh_pixels},
         {"integration",
          {{"pixels", r.integration.pixels},
           {"equations", r.integration.equations},
           {"regions", r.integration.regions},
           {"rms_misfit", r.integration.rms_misfit}}},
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
      {"units", um_per_unit ? "scene units (mesh.ply, mesh.obj); µm (mesh_um.ply, .obj, .stl)"
                : length_unit == "px"
                    ? "px (mesh.ply, mesh.obj): pixels of the images, the pixel size unknown"
                    : "scene units (mesh.ply, mesh.obj), µm per unit unknown"},
      {"um_per_unit", um_per_unit ? nlohmann::json(*um_per_unit) : nlohmann::json(nullptr)}};
  return j;
}

std::string BaselineSummary::BriefReport() const {
  if (se_shading)
    return fmt::format(
        "TSDF of {} views refined by SE shading: {} of {} vertices fitted (median {} views), "
        "secant exponent {:.2f}, rms displacement {:.3g} scene units; {:.2f} s; wrote {}",
        views, se_shading->fitted, se_shading->vertices, se_shading->median_views,
        se_shading->exponent, se_shading->rms_displacement, seconds, output.string());
  if (tsdf)
    return fmt::format(
        "TSDF of {} views: voxel {:.4g} scene units, band ±{:.4g}; {} blocks of 8³ fused; {} "
        "triangles; {:.2f} s; wrote {}",
        views, tsdf->voxel_size, tsdf->truncation_distance, tsdf->active_blocks, triangles, seconds,
        output.string());
  return fmt::format(
      "photometric stereo on view {} ({} segments at {:.1f}°, {}): {} of {} pixels meshed, {} "
      "triangles; {:.2f} s; wrote {}",
      photometric->view, segments, fmt::join(photometric->azimuths_deg, "°, "),
      photometric->azimuth_source, photometric->mesh_pixels, photometric->pixels, triangles,
      seconds, output.string());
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
  summary.length_unit = LengthUnit(dataset.manifest);
  summary.seconds_reading = clock.Seconds();
  TriangleMesh mesh;
  if (options.method != BaselineMethod::kPhotometric) {
    TsdfStats stats;
    mesh = FuseDatasetDepth(dataset, options.tsdf, &stats);
    if (mesh.Empty())
      ThrowFileError(dataset_path, "the fused coarse depth has no surface inside the scene box");
    summary.tsdf = stats;
    if (options.method == BaselineMethod::kSeShading) {
      SeShadingStats se;
      mesh = RefineWithSeShading(mesh, dataset, options.se_shading, &se);
      summary.se_shading = std::move(se);
    }
  } else {
    PhotometricStereoOptions photometric = options.photometric;
    if (!options.calibration.empty()) {
      DetectorCalibration calibration;
      calibration.parameters = ReadBseParameters(options.calibration, &calibration.azimuths_deg);
      calibration.source = fs::absolute(options.calibration).string();
      photometric.calibration = std::move(calibration);
    }
    PhotometricStereoResult r = PhotometricStereo(dataset, photometric);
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
  const KeptSurface kept = KeepSurface(std::move(mesh), dataset, SurfaceKeep::kAll);
  WriteMeshes(kept.mesh, dataset.manifest.um_per_unit, result.path(), SupportProperties(kept));
  summary.seconds_writing = writing.Seconds();
  summary.seconds = clock.Seconds();
  WriteTextAtomically(result.baseline_record(), summary.ToJson().dump(2) + "\n");
  folder.Commit();
  return summary;
}

}  // namespace semfield
