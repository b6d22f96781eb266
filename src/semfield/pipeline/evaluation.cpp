#include "semfield/pipeline/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "semfield/core/error.h"
#include "semfield/eval/bse_metrics.h"
#include "semfield/eval/rigid_alignment.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/dataset_fingerprint.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/npz.h"
#include "semfield/pipeline/reconstruction_outputs.h"
#include "semfield/pipeline/result_folder.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

// The (K, H, W) float32 shadow_map of an npz as K images.
std::vector<FloatImage> ShadowMaps(const fs::path& path) {
  const NpzArchive archive = ReadNpz(path);
  const NpyArray& a = RequireArray(archive, "shadow_map", path);
  if (a.type != NpyType::kFloat32 || a.shape.size() != 3 || a.fortran_order)
    ThrowFileError(path,
                   "shadow_map must be a C-order float32 (K, H, W) array, is " + a.ShapeString());
  std::vector<FloatImage> maps(a.shape[0], FloatImage(a.shape[1], a.shape[2]));
  for (std::size_t k = 0; k < maps.size(); ++k)
    std::memcpy(maps[k].data(), a.data.data() + k * maps[k].size() * sizeof(float),
                maps[k].size() * sizeof(float));
  return maps;
}

nlohmann::json SurfaceJson(const SurfaceMetrics& m) {
  return {{"chamfer", m.chamfer},
          {"accuracy", m.accuracy},
          {"completeness", m.completeness},
          {"precision", m.precision},
          {"recall", m.recall},
          {"fscore", m.fscore},
          {"normal_error_mean_deg", m.normal_error_mean_deg},
          {"normal_error_median_deg", m.normal_error_median_deg}};
}

nlohmann::json OptionalJson(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
}

// align: the result (in the frame and units of the dataset it was made from) scaled to the
// truth's units and moved onto the truth: first by the two datasets' cameras of the same
// views, then by point-to-plane ICP. Returns the transform; `mesh` is moved.
Alignment AlignToTruth(const Dataset& source, const Dataset& truth, const TriangleMesh& truth_mesh,
                       const SceneBox& region, TriangleMesh& mesh, RigidTransform& from_cameras) {
  if (!source.manifest.um_per_unit || !truth.manifest.um_per_unit)
    ThrowSettingError("align", "needs both datasets in known units (um_per_unit in scene.yaml)");
  const double scale = *source.manifest.um_per_unit / *truth.manifest.um_per_unit;
  for (Eigen::Vector3d& v : mesh.vertices) v *= scale;
  RigidTransform initial;
  if (source.views.size() == truth.views.size()) {
    std::vector<Camera> from;
    for (const View& v : source.views) {
      const Camera& c = v.camera;
      Eigen::Matrix3d K = c.K();
      if (c.projection() == Projection::kOrthographic) K.topRows(2).leftCols(2) /= scale;
      from.emplace_back(c.projection(), K, c.R(), c.t() * scale, c.width(), c.height());
    }
    initial = TransformBetweenCameras(from, truth.Cameras());
  } else {
    spdlog::warn("align: {} views against the truth's {}: ICP starts from the identity",
                 source.views.size(), truth.views.size());
  }
  spdlog::info("align: from the cameras {:.3f}° and ({:.3f}, {:.3f}, {:.3f})", initial.AngleDeg(),
               initial.translation.x(), initial.translation.y(), initial.translation.z());
  from_cameras = initial;
  const Alignment alignment = AlignSurfaces(mesh, truth_mesh, region, initial);
  for (Eigen::Vector3d& v : mesh.vertices) v = alignment.transform(v);
  return alignment;
}

}  // namespace

void EvaluationOptions::Check() const {
  if (!ResultFolder::IsInside(mesh))
    ThrowSettingError("mesh", "'" + mesh + "' must name a file inside the result");
  if (region_um) {
    if (!region_um->lo.allFinite() || !region_um->hi.allFinite() ||
        !(region_um->lo.array() < region_um->hi.array()).all())
      ThrowSettingError("region", "needs finite (xmin, ymin, zmin) < (xmax, ymax, zmax)");
  }
  if (!std::isfinite(surface.fscore_threshold))
    ThrowSettingError("fscore_threshold", "must be a finite distance (µm)");
  surface.Check();
}

std::string EvaluationSummary::BriefReport() const {
  std::string line =
      fmt::format("Chamfer {:.4f} µm, normal error {:.2f}° (median {:.2f}°), F-score {:.3f}",
                  reconstruction.chamfer, reconstruction.normal_error_mean_deg,
                  reconstruction.normal_error_median_deg, reconstruction.fscore);
  line += e_bse ? fmt::format(", E_BSE {:.4f}", *e_bse) : ", E_BSE n/a";
  line += s_shadow ? fmt::format(", S_shadow {:.2f}", *s_shadow) : ", S_shadow n/a";
  const double area = support.supported_area_um2 + support.unsupported_area_um2;
  if (support.supported && area > 0)
    line += fmt::format("; supported part ({:.0f} % of the area): Chamfer {:.4f} µm",
                        100 * support.supported_area_um2 / area, support.supported->chamfer);
  if (view_surface) {
    const ViewSurfaceMetrics& m = view_surface->metrics;
    line += fmt::format(
        "; in view {}: normal error {:.2f}° (median {:.2f}°), relief {:.3f} of {:.3f} µm "
        "({:+.1f} %), height RMS {:.4f} µm",
        view_surface->view, m.normal_error_mean_deg, m.normal_error_median_deg, m.relief_estimate,
        m.relief_truth, 100 * (m.relief_ratio - 1), m.height_rms);
  }
  return line;
}

nlohmann::json EvaluationSummary::ToJson() const {
  nlohmann::json alignment_json;
  if (alignment) {
    const RigidTransform& c = alignment->from_cameras;
    const RigidTransform& T = alignment->transform;
    nlohmann::json cameras_json;
    cameras_json["angle_deg"] = c.AngleDeg();
    cameras_json["translation_um"] = {c.translation.x(), c.translation.y(), c.translation.z()};
    alignment_json = {{"from_cameras", cameras_json},
                      {"rotation", {T.rotation.row(0), T.rotation.row(1), T.rotation.row(2)}},
                      {"translation_um", {T.translation.x(), T.translation.y(), T.translation.z()}},
                      {"angle_deg", T.AngleDeg()},
                      {"point_to_plane_rms_um",
                       {{"before", alignment->rms_before_um}, {"after", alignment->rms_after_um}}},
                      {"iterations", alignment->iterations}};
  }
  nlohmann::json view_json;
  if (view_surface) {
    const ViewSurfaceMetrics& m = view_surface->metrics;
    view_json = {{"view", view_surface->view},
                 {"pixels", m.pixels},
                 {"max_incidence_deg", m.max_incidence_deg},
                 {"normal_error_mean_deg", m.normal_error_mean_deg},
                 {"normal_error_median_deg", m.normal_error_median_deg},
                 {"normal_error_p90_deg", m.normal_error_p90_deg},
                 {"height_rms_um", m.height_rms},
                 {"relief_truth_um", m.relief_truth},
                 {"relief_estimate_um", m.relief_estimate},
                 {"relief_ratio", m.relief_ratio},
                 {"definition",
                  "per pixel of the view, the surface its ray meets first against the truth's, "
                  "where the true normal is within max_incidence_deg of the view axis; relief: "
                  "99th less 1st percentile of the heights; height RMS after their median "
                  "offset"}};
  }
  nlohmann::json support_json = {
      {"supported", support.supported ? SurfaceJson(*support.supported) : nlohmann::json()},
      {"supported_area_um2", support.supported_area_um2},
      {"unsupported_area_um2", support.unsupported_area_um2},
      {"unsupported_accuracy", OptionalJson(support.unsupported_accuracy_um)},
      {"definition",
       fmt::format("a vertex is supported when at least {} of the dataset's views see it first "
                   "along their rays with incidence below {}°, a triangle when two of its "
                   "corners are; the supported triangles are scored as a mesh of their own, the "
                   "others by their accuracy; areas inside the region of interest",
                   support.options.min_views, support.options.max_incidence_deg)}};
  return {{"reconstruction", SurfaceJson(reconstruction)},
          {"support", support_json},
          {"view_surface", view_json},
          {"alignment", alignment_json},
          {"definitions",
           {{"units", "µm"},
            {"truth_mesh", truth_mesh.string()},
            {"truth_samples", fmt::format("area-uniform on the truth mesh, kept where one of the "
                                          "dataset's {} views sees them",
                                          truth_views)},
            {"samples_per_surface", samples_per_surface},
            {"fscore_threshold_um", fscore_threshold_um},
            {"region_of_interest_scene_units",
             {{"lo", {region.lo.x(), region.lo.y(), region.lo.z()}},
              {"hi", {region.hi.x(), region.hi.y(), region.hi.z()}}}},
            {"E_BSE_angles", 600}}},
          {"E_BSE", OptionalJson(e_bse)},
          {"S_shadow", OptionalJson(s_shadow)},
          {"summary", BriefReport()}};
}

void WriteMetrics(const EvaluationSummary& summary, const fs::path& path) {
  WriteTextAtomically(path, summary.ToJson().dump(2) + "\n");
}

EvaluationSummary EvaluateResult(const fs::path& result_path, const fs::path& truth_root,
                                 const EvaluationOptions& args) {
  args.Check();
  // The result is opened (refused if the dataset it names has changed) unless that dataset
  // is gone, e.g. a result copied to another machine: then the truth's dataset must be the
  // data dataset.json recorded. Read once when the truth is the result's own dataset.
  const ResultFolder::DatasetRecord record = ResultFolder(result_path).ReadDatasetRecord();
  std::optional<ResultFolder> opened;
  if (fs::is_directory(record.dataset)) opened = ResultFolder::Open(result_path);
  const bool truth_is_source = opened && fs::equivalent(record.dataset, truth_root);
  std::optional<Dataset> truth_read;
  if (!truth_is_source) truth_read = ReadDataset(truth_root);
  const Dataset& dataset = truth_is_source ? opened->dataset() : *truth_read;
  const ResultFolder result(result_path);
  const std::optional<TruthFolder> truth = TruthOf(truth_root, dataset.manifest);
  if (!truth)
    ThrowFileError(truth_root / "scene.yaml", "names no truth folder (not a simulated dataset)");
  const std::vector<std::string> differences = record.fingerprint.Differences(
      DatasetFingerprint::Of(dataset), "the result's", "the truth's");
  // Aligned, a result of another dataset of the same acquisition (imported from its files)
  // is scored against this one's truth.
  if (!differences.empty() && !args.align)
    ThrowFileError(result_path, "was made from " + record.dataset.string() + ", not from " +
                                    truth_root.string() + ": " + differences.front() +
                                    " (score a result against the dataset it was made from)");
  if (args.align && !opened)
    ThrowFileError(result.dataset_record(),
                   "names the dataset " + record.dataset.string() +
                       ", which is gone: align needs the cameras of the dataset it was made from");
  const double um = dataset.manifest.um_per_unit.value_or(1.0);
  // What some view sees is what a reconstruction can recover: the truth counts only where a
  // view's ray reaches it, so that the substrate under the specimen and faces hidden in the
  // substrate do not count as missing. The whole truth mesh is sampled, since it also
  // occludes (truth/visible_mesh.ply keeps the substrate's large triangles whole).
  const fs::path truth_mesh_path = truth->mesh();
  const TriangleMesh truth_mesh = ReadMesh(truth_mesh_path);
  TriangleMesh reconstruction = ReadMesh(result.path() / args.mesh);
  // Support is a matter of the views the result was made from, in its own frame: found
  // before an alignment moves it.
  EvaluationSummary summary;
  const SurfaceSupport support = ComputeSurfaceSupport(
      reconstruction, (opened ? opened->dataset() : dataset).Cameras(), summary.support.options);
  SurfaceMetricOptions options = args.surface;
  options.truth_views = dataset.Cameras();
  options.fscore_threshold /= um;  // the option is in µm, the meshes in scene units
  if (args.region_um) options.region = SceneBox{args.region_um->lo / um, args.region_um->hi / um};
  if (args.align) {
    RigidTransform from_cameras;
    const Alignment alignment =
        AlignToTruth(opened->dataset(), dataset, truth_mesh,
                     options.region ? *options.region : RegionOfInterest(truth_mesh),
                     reconstruction, from_cameras);
    RigidTransform T = alignment.transform;
    T.translation *= um;
    from_cameras.translation *= um;
    summary.alignment = {.from_cameras = from_cameras,
                         .transform = T,
                         .rms_before_um = alignment.rms_before * um,
                         .rms_after_um = alignment.rms_after * um,
                         .iterations = alignment.iterations};
    spdlog::info(
        "aligned to the truth: {:.3f}° and ({:.3f}, {:.3f}, {:.3f}) µm; point-to-plane "
        "rms {:.4f} → {:.4f} µm in {} iterations",
        T.AngleDeg(), T.translation.x(), T.translation.y(), T.translation.z(),
        alignment.rms_before * um, alignment.rms_after * um, alignment.iterations);
  }
  SurfaceMetrics surface = CompareSurfaces(reconstruction, truth_mesh, options);
  summary.region = surface.region;
  surface.chamfer *= um, surface.accuracy *= um, surface.completeness *= um;
  summary.reconstruction = surface;
  {
    SurfaceMetricOptions part = options;
    part.region = surface.region;
    SupportSplit split = CompareSupportedSurfaces(
        reconstruction, SupportedTriangles(reconstruction, support), truth_mesh, part);
    if (split.supported) {
      SurfaceMetrics& m = *split.supported;
      m.chamfer *= um, m.accuracy *= um, m.completeness *= um;
    }
    summary.support.supported = split.supported;
    if (split.unsupported_accuracy)
      summary.support.unsupported_accuracy_um = *split.unsupported_accuracy * um;
    summary.support.supported_area_um2 = split.supported_area * um * um;
    summary.support.unsupported_area_um2 = split.unsupported_area * um * um;
  }
  summary.truth_mesh = truth_mesh_path;
  summary.truth_views = static_cast<int>(options.truth_views.size());
  summary.samples_per_surface = options.samples;
  summary.fscore_threshold_um = args.surface.fscore_threshold;
  // A result without a learned detector model or shadow maps (a baseline of SPEC §11, a
  // reconstruction run without view maps) has no E_BSE or S_shadow. The truth's Φ̄ and ψ̄ are
  // in the acquisition's intensity, the result's in its own dataset's: one imported from
  // 16-bit files is stretched (Manifest::bse_intensity_scale).
  const double intensity_scale =
      opened ? opened->dataset().manifest.bse_intensity_scale.value_or(1.0) : 1.0;
  if (fs::exists(result.bse_parameters())) {
    const BseForwardModel model(dataset.manifest.segment_azimuths_deg);
    BseParameters truth_phi = ReadBseParameters(truth->bse_parameters());
    for (std::vector<double>* gains : {&truth_phi.c, &truth_phi.d, &truth_phi.e})
      for (double& g : *gains) g *= intensity_scale;
    summary.e_bse = BseModelError(model, truth_phi, ReadBseParameters(result.bse_parameters()));
  }
  // A photometric result claims the surface of its view: judged there as a height map.
  const nlohmann::json baseline = ReadJsonOrNull(result.baseline_record());
  if (baseline.is_object() && baseline.value("method", "") == "photometric" &&
      baseline.contains("view") && baseline["view"].is_number_integer()) {
    const int index = baseline["view"].get<int>();
    if (index < 1 || index > static_cast<int>(dataset.views.size()))
      ThrowFileError(result.baseline_record(),
                     "names view " + std::to_string(index) + ", which the truth's dataset lacks");
    const TruthViewSurface view_truth = ReadTruthViewSurface(truth->view_maps(index));
    ViewSurfaceMetrics m = CompareInView(reconstruction, dataset.views[index - 1].camera,
                                         view_truth.z_depth, view_truth.normal);
    m.height_rms *= um, m.relief_truth *= um, m.relief_estimate *= um;
    summary.view_surface = EvaluationSummary::ViewReport{index, m};
  }
  const auto first_bse_view = std::find_if(dataset.views.begin(), dataset.views.end(),
                                           [](const View& v) { return v.HasBse(); });
  if (first_bse_view != dataset.views.end() &&
      fs::exists(result.view_maps(first_bse_view->index))) {
    std::vector<std::vector<FloatImage>> true_maps, estimated;
    for (const View& view : dataset.views) {
      if (!view.HasBse()) continue;
      true_maps.push_back(ShadowMaps(truth->view_maps(view.index)));
      for (FloatImage& map : true_maps.back()) map *= static_cast<float>(intensity_scale);
      estimated.push_back(ShadowMaps(result.view_maps(view.index)));
      if (estimated.back().front().rows() != true_maps.back().front().rows())
        ThrowFileError(result.view_maps(view.index),
                       "view maps are not at full resolution (output.view_map_stride must be 1)");
    }
    summary.s_shadow = ShadowScore(true_maps, estimated);
  }
  return summary;
}

}  // namespace semfield
