#include "semfield/io/dataset_report.h"

#include <fmt/format.h>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace semfield {
namespace {

// Thresholds for warnings: each names a symptom that has cost a reconstruction before.
constexpr double kLowCoverage = 0.05;        // a view that barely sees the coarse geometry
constexpr double kSaturated = 0.01;          // clipped BSE pixels bias the forward model
constexpr double kPrincipalOffset = 0.25;    // of the image size: a mis-scaled K
constexpr double kPixelSizeMismatch = 0.01;  // manifest pixel size vs K (orthographic)

double Degrees(double r) { return r * 180.0 / std::numbers::pi; }

}  // namespace

DatasetReport InspectDataset(const Dataset& dataset) {
  DatasetReport report;
  Eigen::Vector3d mean_axis = Eigen::Vector3d::Zero();
  for (const View& view : dataset.views) mean_axis += view.camera.ViewDirection();
  mean_axis.normalize();

  for (const View& view : dataset.views) {
    ViewReport r;
    r.index = view.index;
    r.has_bse = view.HasBse();
    r.has_se = view.se.has_value();
    Eigen::Index valid = 0;
    double confidence = 0;
    for (Eigen::Index i = 0; i < view.depth.size(); ++i) {
      if (std::isnan(view.depth.data()[i])) continue;
      ++valid;
      confidence += view.confidence.data()[i];
    }
    r.depth_coverage = view.HasDepth() ? static_cast<double>(valid) / view.depth.size() : 0;
    r.mean_confidence = valid ? confidence / valid : 0;
    r.tilt_deg =
        Degrees(std::acos(std::clamp(view.camera.ViewDirection().dot(mean_axis), -1.0, 1.0)));
    for (const ByteImage& segment : view.segments) {
      const Eigen::Index clipped =
          (segment.array() == 0).count() + (segment.array() == 255).count();
      r.saturated_fraction =
          std::max(r.saturated_fraction, static_cast<double>(clipped) / segment.size());
    }
    report.bse_views += r.has_bse;

    const std::string name = fmt::format("view {:03d}", view.index);
    if (view.HasDepth() && r.depth_coverage < kLowCoverage)
      report.warnings.push_back(fmt::format("{}: coarse depth covers only {:.1f} % of the image",
                                            name, 100 * r.depth_coverage));
    if (valid && r.mean_confidence == 0)
      report.warnings.push_back(
          name + ": confidence is zero everywhere (depth gets the 0.01 floor weight)");
    if (r.saturated_fraction > kSaturated)
      report.warnings.push_back(
          fmt::format("{}: {:.1f} % of a segment's pixels are clipped at 0 or 255", name,
                      100 * r.saturated_fraction));
    const Eigen::Matrix3d& K = view.camera.K();
    const double dx = std::abs(K(0, 2) - 0.5 * view.camera.width()) / view.camera.width();
    const double dy = std::abs(K(1, 2) - 0.5 * view.camera.height()) / view.camera.height();
    if (dx > kPrincipalOffset || dy > kPrincipalOffset)
      report.warnings.push_back(
          fmt::format("{}: principal point ({:.1f}, {:.1f}) is far from the image centre", name,
                      K(0, 2), K(1, 2)));
    if (view.HasBse()) {
      bool identical = true;
      for (size_t q = 1; q < view.segments.size(); ++q)
        identical &= view.segments[q] == view.segments[0];
      if (identical)
        report.warnings.push_back(name + ": all segment images are identical (no BSE contrast)");
    }
    const auto& m = dataset.manifest;
    if (m.projection == Projection::kOrthographic && m.pixel_size_um && m.um_per_unit) {
      const double from_K = view.camera.PixelSizeX() * *m.um_per_unit;
      if (std::abs(from_K - *m.pixel_size_um) > kPixelSizeMismatch * *m.pixel_size_um)
        report.warnings.push_back(
            fmt::format("{}: K gives {:.5g} µm per pixel, the manifest {:.5g}", name, from_K,
                        *m.pixel_size_um));
    }
    report.views.push_back(r);
  }
  for (size_t i = 0; i < dataset.views.size(); ++i)
    for (size_t j = i + 1; j < dataset.views.size(); ++j)
      if (dataset.views[i].camera.Extrinsic().isApprox(dataset.views[j].camera.Extrinsic(), 1e-12))
        report.warnings.push_back(fmt::format("views {:03d} and {:03d} have the same pose",
                                              dataset.views[i].index, dataset.views[j].index));
  if (dataset.manifest.projection == Projection::kPinhole && !FindManifest(dataset.root))
    report.warnings.push_back(
        "no scene.yaml: assuming pinhole cameras, 4Q-BSE at the ZEISS angles, unknown scale");
  if (dataset.manifest.scene_in_pixels)
    report.warnings.push_back(
        "lengths in pixels of the images (scene_unit px): the pixel size is unknown, no result "
        "is in µm");
  else if (!dataset.manifest.um_per_unit)
    report.warnings.push_back(
        "scale unknown (no um_per_unit): results are reported in scene units only");
  report.scene_box_from_manifest = dataset.manifest.scene_box.has_value();
  if (!dataset.HasCoarseDepth()) {
    report.warnings.push_back(
        "no view has coarse depth (cameras only): reconstruct needs coarse geometry first");
    if (!report.scene_box_from_manifest) return report;
  }
  report.scene_box = DatasetSceneBox(dataset);
  // Depth whose point lies outside the box: outliers, values meant as "none" (−1e30, 0), or
  // a box set apart from the data, and the substrate beyond the views' common field, which
  // the box leaves out by design (SceneBoxOptions::common_view_fraction). Training uses none
  // of it as targets; only the first kinds are worth a warning, so they are counted against
  // the bounds of every point (SPEC §3's box).
  SceneBoxOptions every_point;
  every_point.common_view_fraction = 0;
  const SceneBox outlier_box = DatasetSceneBox(dataset, every_point);
  std::int64_t depth_pixels = 0, outside = 0;
  for (std::size_t v = 0; v < dataset.views.size(); ++v) {
    const View& view = dataset.views[v];
    const FloatImage distance = RayDistanceDepth(view.camera, view.depth);
    std::int64_t view_outside = 0, view_pixels = 0;
    for (int row = 0; row < distance.rows(); ++row)
      for (int col = 0; col < distance.cols(); ++col) {
        const float d = distance(row, col);
        if (std::isnan(d)) continue;
        ++view_pixels;
        view_outside += !outlier_box.Contains(view.camera.PixelCentreRay(col, row).At(d));
      }
    report.views[v].depth_outside_box = view_outside;
    depth_pixels += view_pixels;
    outside += view_outside;
    if (view_outside > 0 && view_pixels > 0)
      report.warnings.push_back(fmt::format(
          "view {:03d}: {} coarse depth pixels ({:.2g} %) lie outside the scene box (outliers, or "
          "values meant as none?); they are not used as depth targets",
          view.index, view_outside, 100.0 * view_outside / view_pixels));
  }
  if (depth_pixels > 0 && outside > 0.99 * depth_pixels)
    report.warnings.push_back(
        "the scene box holds under 1 % of the coarse depth points: it is not where the data is, "
        "and reconstruct will refuse it");
  return report;
}

}  // namespace semfield
