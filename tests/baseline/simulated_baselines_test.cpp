// Closed loop on a small simulated dataset (SPEC §9): both baselines against the truth,
// scored as `semfield eval` scores a reconstruction (SPEC §10).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/baseline/photometric_stereo.h"
#include "semfield/baseline/se_shading.h"
#include "semfield/baseline/tsdf_fusion.h"
#include "semfield/eval/surface_metrics.h"
#include "semfield/eval/view_metrics.h"
#include "semfield/io/dataset.h"
#include "semfield/io/mesh_io.h"
#include "semfield/pipeline/reconstruction_outputs.h"
#include "semfield/sim/specimens.h"
#include "support/small_terrace.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

// Area-weighted mean z component of the triangle normals (counter-clockwise seen from
// outside), over the area.
double UpwardArea(const TriangleMesh& mesh) {
  double up = 0, area = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d n = (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                                  .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    up += 0.5 * n.z();
    area += 0.5 * n.norm();
  }
  return up / area;
}

// A terrace seen in five views (untilted, ±30° about both axes), 96×72 px.
class SimulatedTerrace : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    testing::SimulateSmallTerrace(dir_->path(), {},
                                  {{TiltAxis::kX, -30},
                                   {TiltAxis::kNone, 0},
                                   {TiltAxis::kX, 30},
                                   {TiltAxis::kY, -30},
                                   {TiltAxis::kY, 30}});
    dataset_ = new Dataset(ReadDataset(dir_->path()));
    truth_ = new TriangleMesh(ReadMesh(dir_->path() / "truth" / "visible_mesh.ply"));
    metric_options_.samples = 20000;
    coarse_ = CompareSurfaces(ReadMesh(dir_->path() / "truth" / "coarse_mesh.ply"), *truth_,
                              metric_options_);
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete dataset_;
    delete dir_;
  }

  static testing::TempDir* dir_;
  static Dataset* dataset_;
  static TriangleMesh* truth_;
  static inline SurfaceMetricOptions metric_options_;
  static inline SurfaceMetrics coarse_;
};
testing::TempDir* SimulatedTerrace::dir_ = nullptr;
Dataset* SimulatedTerrace::dataset_ = nullptr;
TriangleMesh* SimulatedTerrace::truth_ = nullptr;

TEST_F(SimulatedTerrace, TsdfOfTheCoarseDepthIsAsGoodAsTheCoarseGeometry) {
  TsdfStats stats;
  const TriangleMesh mesh = FuseDatasetDepth(*dataset_, {}, &stats);
  ASSERT_FALSE(mesh.Empty());
  const SurfaceMetrics m = CompareSurfaces(mesh, *truth_, metric_options_);
  std::printf(
      "TSDF: voxel %.3f µm, %zu triangles, %.2f s; Chamfer %.3f µm (accuracy %.3f, completeness "
      "%.3f), F-score %.3f, normal error %.1f°, upward %.2f; coarse geometry: Chamfer %.3f µm "
      "(accuracy %.3f, completeness %.3f), F-score %.3f, normal error %.1f°\n",
      stats.voxel_size, mesh.triangles.size(),
      stats.seconds_activation + stats.seconds_fusion + stats.seconds_meshing, m.chamfer,
      m.accuracy, m.completeness, m.fscore, m.normal_error_mean_deg, UpwardArea(mesh),
      coarse_.chamfer, coarse_.accuracy, coarse_.completeness, coarse_.fscore,
      coarse_.normal_error_mean_deg);
  // The fusion reproduces the coarse geometry: Chamfer, F-score and normal error all close to
  // the coarse mesh's.
  EXPECT_LT(m.chamfer, 1.1 * coarse_.chamfer);
  EXPECT_GT(m.fscore, 0.9 * coarse_.fscore);
  EXPECT_LT(m.normal_error_mean_deg, coarse_.normal_error_mean_deg + 3);
  // Outward: most of a terrace on its substrate faces up.
  EXPECT_GT(UpwardArea(mesh), 0.5);
}

// The coarse mesh the depth maps were rendered from lies on them: where its vertices are
// seen, their offset to the coarse depth (coarse_offset_um) is the depth's change within a
// pixel, nearly nothing on the flat substrate and the terrace's top.
TEST_F(SimulatedTerrace, TheCoarseMeshLiesOnTheCoarseDepth) {
  const KeptSurface coarse = KeepSurface(ReadMesh(dir_->path() / "truth" / "coarse_mesh.ply"),
                                         *dataset_, SurfaceKeep::kAll);
  std::vector<float> offsets;
  for (std::size_t i = 0; i < coarse.mesh.vertices.size(); ++i)
    if (coarse.support.supported[i] && std::isfinite(coarse.coarse_offset_um[i]))
      offsets.push_back(std::abs(coarse.coarse_offset_um[i]));
  ASSERT_GT(offsets.size(), coarse.support.SupportedVertices() / 2);
  std::sort(offsets.begin(), offsets.end());
  const double pixel = dataset_->views.front().camera.PixelSizeX();
  std::printf("coarse mesh against its depth: median %.4f, 90th percentile %.4f µm (pixel %.3f)\n",
              offsets[offsets.size() / 2], offsets[offsets.size() * 9 / 10], pixel);
  EXPECT_LT(offsets[offsets.size() / 2], 0.1 * pixel);
  EXPECT_LT(offsets[offsets.size() * 9 / 10], pixel);
  // Shifted by 1 µm along the untilted view's beam (down), the mesh lies 1 µm behind it there.
  TriangleMesh lowered = coarse.mesh;
  for (Eigen::Vector3d& v : lowered.vertices) v.z() -= 1;
  const KeptSurface below = KeepSurface(std::move(lowered), *dataset_, SurfaceKeep::kAll);
  std::vector<float> shifted;
  for (std::size_t i = 0; i < below.mesh.vertices.size(); ++i)
    if (below.support.incidence_deg[i] >= 0 && below.support.incidence_deg[i] < 5 &&
        std::isfinite(below.coarse_offset_um[i]))
      shifted.push_back(below.coarse_offset_um[i]);
  ASSERT_GT(shifted.size(), 100u);
  std::nth_element(shifted.begin(), shifted.begin() + shifted.size() / 2, shifted.end());
  EXPECT_NEAR(shifted[shifted.size() / 2], 1.0, 0.05);
}

TEST_F(SimulatedTerrace, PhotometricStereoOfTheTopViewGivesAFacingHeightField) {
  const PhotometricStereoResult result = PhotometricStereo(*dataset_, {});
  EXPECT_EQ(result.view, 2);  // the untilted one
  ASSERT_FALSE(result.mesh.Empty());
  const SurfaceMetrics m = CompareSurfaces(result.mesh, *truth_, metric_options_);
  std::printf(
      "photometric stereo: view %d, %zu triangles; Chamfer %.3f µm (accuracy %.3f, "
      "completeness %.3f), normal error %.1f°, upward %.2f\n",
      result.view, result.mesh.triangles.size(), m.chamfer, m.accuracy, m.completeness,
      m.normal_error_mean_deg, UpwardArea(result.mesh));
  // Normals better than the coarse mesh's, a Chamfer distance a little worse (the BSE images
  // carry the normals; the integrated heights drift with the slope errors).
  EXPECT_LT(m.chamfer, 1.5 * coarse_.chamfer);
  EXPECT_LT(m.normal_error_mean_deg, 25);
  EXPECT_GT(UpwardArea(result.mesh), 0.9);  // the untilted camera looks down
}

// One view of a Vickers imprint in a pad, every face within the model's range, simulated
// (shadow rays, noise, the simulator's unequal segment gains) with its layout turned 10° from
// the nominal one: from the images alone, the azimuths within 5°, the slopes within 2° and
// the relief within 10 % (issue 37's bar), for 4Q and 3Q.
TEST(SimulatedIndent, OneViewGivesSlopesReliefAndAzimuths) {
  for (const DetectorType type : {DetectorType::k4Q, DetectorType::k3Q}) {
    SCOPED_TRACE(std::string(ToString(type)));
    testing::TempDir dir;
    SimulationOptions options;
    options.width = 160;
    options.height = 120;
    options.views = {{TiltAxis::kNone, 0}};
    options.shadow_rays_per_segment = 16;
    options.se_images = false;
    options.detector_type = type;
    const std::vector<double> nominal = DefaultSegmentAzimuthsDeg(type);
    options.detector.segment_azimuths_deg = nominal;
    for (double& a : options.detector.segment_azimuths_deg) a += 10;
    Simulate(MakeSpecimen(ProceduralSpecimen::kIndent, {}), options, dir.path());
    Dataset dataset = ReadDataset(dir.path());
    // As imported: the detector's defaults, not known to be right.
    dataset.manifest.segment_azimuths_deg = nominal;
    dataset.manifest.segment_azimuths_source = AzimuthSource::kDefault;
    const PhotometricStereoResult result = PhotometricStereo(dataset, {});
    const TruthViewSurface truth = ReadTruthViewSurface(dir.path() / "truth" / "001.npz");
    const ViewSurfaceMetrics m =
        CompareInView(result.mesh, dataset.views[0].camera, truth.z_depth, truth.normal);
    double azimuth_error = 0;
    for (std::size_t i = 0; i < nominal.size(); ++i)
      azimuth_error =
          std::max(azimuth_error,
                   std::abs(std::remainder(
                       result.azimuths_deg[i] - options.detector.segment_azimuths_deg[i], 360.0)));
    std::printf(
        "%s indent, one view: azimuths within %.2f°; normal error %.2f° (median %.2f°, 90%% "
        "%.2f°) over %lld px; relief %.3f of %.3f µm; height RMS %.3f µm\n",
        std::string(ToString(type)).c_str(), azimuth_error, m.normal_error_mean_deg,
        m.normal_error_median_deg, m.normal_error_p90_deg, static_cast<long long>(m.pixels),
        m.relief_estimate, m.relief_truth, m.height_rms);
    EXPECT_EQ(result.azimuth_source, "estimated");
    EXPECT_LT(azimuth_error, 5);
    EXPECT_LT(m.normal_error_median_deg, 2);
    EXPECT_LT(m.normal_error_mean_deg, 2);
    EXPECT_NEAR(m.relief_ratio, 1, 0.1);
    EXPECT_GT(m.pixels, options.width * options.height / 2);
  }
}

// An SE-only tilt series of the terrace (the paper's 37 views, 96×72 px): the shading
// refinement takes the fused coarse surface's normal error down by a fifth at least, and
// keeps it as close to the truth (SE images alone, no BSE detector).
TEST(SimulatedSeSeries, ShadingRefinementLowersTheFusedSurfacesNormalError) {
  testing::TempDir dir;
  SimulationOptions options;
  options.width = 96;
  options.height = 72;
  options.bse_images = false;
  Simulate(MakeSpecimen(ProceduralSpecimen::kTerrace, {}), options, dir.path());
  const Dataset dataset = ReadDataset(dir.path());
  // Scored as `semfield eval` scores: the truth where some view sees it.
  const TriangleMesh truth = ReadMesh(dir.path() / "truth" / "mesh.ply");
  SurfaceMetricOptions metric_options;
  metric_options.samples = 20000;
  for (const View& view : dataset.views) metric_options.truth_views.push_back(view.camera);
  const TriangleMesh fused = FuseDatasetDepth(dataset, {});
  SeShadingStats stats;
  const TriangleMesh refined = RefineWithSeShading(fused, dataset, {}, &stats);
  const SurfaceMetrics before = CompareSurfaces(fused, truth, metric_options);
  const SurfaceMetrics after = CompareSurfaces(refined, truth, metric_options);
  std::printf(
      "SE-only terrace: %zu of %zu vertices fitted (median %.0f views), exponent %.2f, residual "
      "%.4f (mesh normals %.4f); normal error %.1f° → %.1f°, Chamfer %.3f → %.3f µm; %.2f s\n",
      stats.fitted, stats.vertices, stats.median_views, stats.exponent,
      stats.rms_log_residual_fitted, stats.rms_log_residual_mesh, before.normal_error_mean_deg,
      after.normal_error_mean_deg, before.chamfer, after.chamfer, stats.seconds);
  EXPECT_GT(stats.fitted, stats.vertices / 2);
  EXPECT_LT(stats.rms_log_residual_fitted, stats.rms_log_residual_mesh);
  EXPECT_LT(after.normal_error_mean_deg, 0.8 * before.normal_error_mean_deg);
  EXPECT_LT(after.chamfer, 1.05 * before.chamfer);
}

}  // namespace
}  // namespace semfield
