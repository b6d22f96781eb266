#include "semfield/pipeline/evaluation.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "semfield/core/error.h"
#include "semfield/eval/bse_metrics.h"
#include "semfield/eval/rigid_alignment.h"
#include "semfield/io/dataset.h"
#include "semfield/io/dataset_fingerprint.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/npz.h"
#include "semfield/pipeline/reconstruction_outputs.h"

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

// --align: the result (in the frame and units of the dataset it was made from) scaled to the
// truth's units and moved onto the truth: first by the two datasets' cameras of the same
// views, then by point-to-plane ICP. Returns the transform; `mesh` is moved.
Alignment AlignToTruth(const fs::path& result, const std::string& made_from, const Dataset& truth,
                       const TriangleMesh& truth_mesh, const SceneBox& region, TriangleMesh& mesh,
                       RigidTransform& from_cameras) {
  if (made_from.empty())
    ThrowFileError(result, "records no dataset it was made from: --align needs its cameras");
  const Dataset source = ReadDataset(made_from);
  if (!source.manifest.um_per_unit || !truth.manifest.um_per_unit)
    ThrowSettingError("--align", "needs both datasets in known units (um_per_unit in scene.yaml)");
  const double scale = *source.manifest.um_per_unit / *truth.manifest.um_per_unit;
  for (Eigen::Vector3d& v : mesh.vertices) v *= scale;
  RigidTransform initial;
  if (source.views.size() == truth.views.size()) {
    std::vector<Camera> from, to;
    for (const View& v : source.views) {
      const Camera& c = v.camera;
      Eigen::Matrix3d K = c.K();
      if (c.projection() == Projection::kOrthographic) K.topRows(2).leftCols(2) /= scale;
      from.emplace_back(c.projection(), K, c.R(), c.t() * scale, c.width(), c.height());
    }
    for (const View& v : truth.views) to.push_back(v.camera);
    initial = TransformBetweenCameras(from, to);
  } else {
    spdlog::warn("--align: {} views against the truth's {}: ICP starts from the identity",
                 source.views.size(), truth.views.size());
  }
  spdlog::info("--align: from the cameras {:.3f}° and ({:.3f}, {:.3f}, {:.3f})", initial.AngleDeg(),
               initial.translation.x(), initial.translation.y(), initial.translation.z());
  from_cameras = initial;
  const Alignment alignment = AlignSurfaces(mesh, truth_mesh, region, initial);
  for (Eigen::Vector3d& v : mesh.vertices) v = alignment.transform(v);
  return alignment;
}

}  // namespace

nlohmann::json EvaluateResult(const fs::path& result, const fs::path& truth_root,
                              const EvaluationOptions& args) {
  const Dataset dataset = ReadDataset(truth_root);
  if (!dataset.manifest.truth)
    ThrowFileError(truth_root / "scene.yaml", "names no truth folder (not a simulated dataset)");
  const fs::path truth = truth_root / *dataset.manifest.truth;
  std::string made_from;
  if (const auto recorded = ReadDatasetRecord(result, &made_from)) {
    const std::vector<std::string> differences =
        recorded->Differences(DatasetFingerprint::Of(dataset), "the result's", "the truth's");
    // Aligned, a result of another dataset of the same acquisition (imported from its files)
    // is scored against this one's truth.
    if (!differences.empty() && !args.align)
      ThrowFileError(result, "was made from " + made_from + ", not from " + truth_root.string() +
                                 ": " + differences.front() +
                                 " (score a result against the dataset it was made from)");
  } else {
    spdlog::warn(
        "{} records no dataset (made before semfield wrote dataset.json): the truth "
        "is taken to belong to it",
        result.string());
  }
  const double um = dataset.manifest.um_per_unit.value_or(1.0);
  // What some view sees is what a reconstruction can recover: the truth counts only where a
  // view's ray reaches it, so that the substrate under the specimen and faces hidden in the
  // substrate do not count as missing. The whole truth mesh is sampled, since it also
  // occludes (truth/visible_mesh.ply keeps the substrate's large triangles whole).
  const fs::path truth_mesh_path = truth / "mesh.ply";
  const TriangleMesh truth_mesh = ReadMesh(truth_mesh_path);
  TriangleMesh reconstruction = ReadMesh(result / args.mesh);
  SurfaceMetricOptions options = args.surface;
  for (const View& view : dataset.views) options.truth_views.push_back(view.camera);
  options.fscore_threshold /= um;  // the option is in µm, the meshes in scene units
  if (args.region_um) options.region = SceneBox{args.region_um->lo / um, args.region_um->hi / um};
  nlohmann::json alignment_json;
  if (args.align) {
    RigidTransform from_cameras;
    const Alignment alignment =
        AlignToTruth(result, made_from, dataset, truth_mesh,
                     options.region ? *options.region : RegionOfInterest(truth_mesh),
                     reconstruction, from_cameras);
    const RigidTransform& T = alignment.transform;
    nlohmann::json cameras_json;
    cameras_json["angle_deg"] = from_cameras.AngleDeg();
    cameras_json["translation_um"] = {from_cameras.translation.x() * um,
                                      from_cameras.translation.y() * um,
                                      from_cameras.translation.z() * um};
    alignment_json = {
        {"from_cameras", cameras_json},
        {"rotation", {T.rotation.row(0), T.rotation.row(1), T.rotation.row(2)}},
        {"translation_um",
         {T.translation.x() * um, T.translation.y() * um, T.translation.z() * um}},
        {"angle_deg", T.AngleDeg()},
        {"point_to_plane_rms_um",
         {{"before", alignment.rms_before * um}, {"after", alignment.rms_after * um}}},
        {"iterations", alignment.iterations}};
    spdlog::info(
        "aligned to the truth: {:.3f}° and ({:.3f}, {:.3f}, {:.3f}) µm; point-to-plane "
        "rms {:.4f} → {:.4f} µm in {} iterations",
        T.AngleDeg(), T.translation.x() * um, T.translation.y() * um, T.translation.z() * um,
        alignment.rms_before * um, alignment.rms_after * um, alignment.iterations);
  }
  const SurfaceMetrics surface = CompareSurfaces(reconstruction, truth_mesh, options);
  auto in_um = [&](SurfaceMetrics m) {
    m.chamfer *= um, m.accuracy *= um, m.completeness *= um;
    return m;
  };
  nlohmann::json out = {
      {"reconstruction", SurfaceJson(in_um(surface))},
      {"alignment", alignment_json},
      {"definitions",
       {{"units", "µm"},
        {"truth_mesh", truth_mesh_path.string()},
        {"truth_samples", fmt::format("area-uniform on the truth mesh, kept where one of the "
                                      "dataset's {} views sees them",
                                      options.truth_views.size())},
        {"samples_per_surface", options.samples},
        {"fscore_threshold_um", args.surface.fscore_threshold},
        {"region_of_interest_scene_units",
         {{"lo", {surface.region.lo.x(), surface.region.lo.y(), surface.region.lo.z()}},
          {"hi", {surface.region.hi.x(), surface.region.hi.y(), surface.region.hi.z()}}}},
        {"E_BSE_angles", 600}}}};
  std::string summary =
      fmt::format("Chamfer {:.4f} µm, normal error {:.2f}° (median {:.2f}°), F-score {:.3f}",
                  surface.chamfer * um, surface.normal_error_mean_deg,
                  surface.normal_error_median_deg, surface.fscore);
  // A result without a learned detector model or shadow maps (a baseline of SPEC §11, a
  // reconstruction run without view maps) has no E_BSE or S_shadow: null, "n/a" in the summary.
  if (fs::exists(result / "bse_parameters.json")) {
    const BseForwardModel model(dataset.manifest.segment_azimuths_deg);
    const double e = BseModelError(model, ReadBseParameters(truth / "bse_parameters.json"),
                                   ReadBseParameters(result / "bse_parameters.json"));
    out["E_BSE"] = e;
    summary += fmt::format(", E_BSE {:.4f}", e);
  } else {
    out["E_BSE"] = nullptr;
    summary += ", E_BSE n/a";
  }
  const auto first_bse_view = std::find_if(dataset.views.begin(), dataset.views.end(),
                                           [](const View& v) { return v.HasBse(); });
  if (first_bse_view != dataset.views.end() &&
      fs::exists(result / "views" / (ViewFileStem(first_bse_view->index) + ".npz"))) {
    std::vector<std::vector<FloatImage>> true_maps, estimated;
    for (const View& view : dataset.views) {
      if (!view.HasBse()) continue;
      const std::string name = ViewFileStem(view.index) + ".npz";
      true_maps.push_back(ShadowMaps(truth / name));
      estimated.push_back(ShadowMaps(result / "views" / name));
      if (estimated.back().front().rows() != true_maps.back().front().rows())
        ThrowFileError(result / "views" / name,
                       "view maps are not at full resolution (output.view_map_stride must be 1)");
    }
    const double s = ShadowScore(true_maps, estimated);
    out["S_shadow"] = s;
    summary += fmt::format(", S_shadow {:.2f}", s);
  } else {
    out["S_shadow"] = nullptr;
    summary += ", S_shadow n/a";
  }
  out["summary"] = summary;
  return out;
}

}  // namespace semfield
