#include "semfield/baseline/se_shading.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/baseline/tsdf_fusion.h"
#include "semfield/core/error.h"
#include "semfield/core/stage.h"
#include "semfield/physics/bse_model.h"

namespace semfield {
namespace {

constexpr double kRadius = 1.0;  // a sphere at the origin
constexpr int kSize = 100;       // pixels per side
constexpr double kPixel = 0.03;  // scene units (orthographic)

// The law the images are rendered with: SE = A(p)·exp(log f(m)), log f as se_shading.h has it.
constexpr double kExponent = 1.0;
const double kDirectional[5] = {0.06, -0.04, 0.0, 0.0, 0.0};

// Stage tilts about both axes, −40° … 40° in 10° steps (17 views): the views see the
// upper part of the sphere, within 40° + 70° of the top.
std::vector<Camera> StageCameras() {
  StagePlanOptions plan;
  plan.tilt_min_deg = -40;
  plan.tilt_max_deg = 40;
  plan.tilt_step_deg = 10;
  plan.distance = 20;
  Eigen::Matrix3d K;
  K << 1 / kPixel, 0, kSize / 2.0, 0, 1 / kPixel, kSize / 2.0, 0, 0, 1;
  std::vector<Camera> cameras;
  for (const StagePose& pose : PlanStagePoses(plan))
    cameras.emplace_back(Projection::kOrthographic, K, pose.R, Eigen::Vector3d(0, 0, plan.distance),
                         kSize, kSize);
  return cameras;
}

// The albedo: smooth, fixed to the surface, ±15 %.
double Albedo(const Eigen::Vector3d& p) {
  return 1 + 0.15 * std::sin(7 * p.x()) * std::cos(5 * p.y() + 2 * p.z());
}

struct Scene {
  Dataset dataset;
  std::vector<FloatImage> depths;
};

// Each view's exact depth and its SE image (8 bits, as a file holds it). `gain` scales
// every view's brightness by 1 + gain·(view − middle).
Scene MakeScene(double gain = 0) {
  Scene scene;
  scene.dataset.root = "sphere";
  const std::vector<Camera> cameras = StageCameras();
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    const Camera& camera = cameras[k];
    FloatImage depth = FloatImage::Constant(kSize, kSize, std::nanf(""));
    ByteImage se = ByteImage::Zero(kSize, kSize);
    const double brightness = 1 + gain * (static_cast<double>(k) - cameras.size() / 2.0);
    for (int r = 0; r < kSize; ++r)
      for (int c = 0; c < kSize; ++c) {
        const Ray ray = camera.PixelCentreRay(c, r);
        const double b = ray.origin.dot(ray.direction);
        const double disc = b * b - (ray.origin.squaredNorm() - kRadius * kRadius);
        if (disc < 0) continue;
        const Eigen::Vector3d p = ray.At(-b - std::sqrt(disc));
        depth(r, c) = static_cast<float>(camera.WorldToCamera(p).z());
        const Eigen::Vector3d m = BseCameraNormal(p.normalized(), camera.R());
        const double log_f = -kExponent * std::log(std::max(m.z(), 0.25)) +
                             kDirectional[0] * m.x() + kDirectional[1] * m.y();
        const double value = 0.3 * brightness * Albedo(p) * std::exp(log_f);
        se(r, c) = static_cast<std::uint8_t>(std::clamp(std::lround(255 * value), 0l, 255l));
      }
    scene.dataset.views.push_back({.index = static_cast<int>(k) + 1, .camera = camera, .se = se});
    scene.depths.push_back(std::move(depth));
  }
  return scene;
}

TriangleMesh Fuse(const Scene& scene) {
  std::vector<TsdfView> views;
  for (std::size_t k = 0; k < scene.depths.size(); ++k)
    views.push_back({&scene.dataset.views[k].camera, &scene.depths[k], nullptr});
  TsdfOptions options;
  options.voxel_size = 0.03;
  return FuseDepthMaps(views, {Eigen::Vector3d::Constant(-1.5), Eigen::Vector3d::Constant(1.5)},
                       options);
}

// Mean angle (degrees) between the triangles' normals and the sphere's, over the triangles
// within 60° of the top (what the views see well), area-weighted; and the RMS distance of
// the vertices there from the sphere.
struct SphereError {
  double normal_deg = 0, radial = 0;
};
SphereError ErrorOnTop(const TriangleMesh& mesh) {
  double angle = 0, area = 0, radial = 0;
  int vertices = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d centre =
        (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3;
    if (centre.normalized().z() < 0.5) continue;
    const Eigen::Vector3d n = (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                                  .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const double a = 0.5 * n.norm();
    angle += a * std::acos(std::clamp(n.normalized().dot(centre.normalized()), -1.0, 1.0));
    area += a;
  }
  for (const Eigen::Vector3d& v : mesh.vertices)
    if (v.normalized().z() >= 0.5) radial += std::pow(v.norm() - kRadius, 2), ++vertices;
  return {angle / area * 180 / std::numbers::pi, std::sqrt(radial / vertices)};
}

TEST(SeShading, LearnsTheLawTheImagesFollowAndKeepsAnExactSurface) {
  const Scene scene = MakeScene(/*gain=*/0.01);
  const TriangleMesh fused = Fuse(scene);
  ASSERT_FALSE(fused.Empty());
  SeShadingStats stats;
  const TriangleMesh refined = RefineWithSeShading(fused, scene.dataset, {}, &stats);
  const SphereError before = ErrorOnTop(fused), after = ErrorOnTop(refined);
  std::printf(
      "exact sphere: exponent %.3f, directional %.3f %.3f, brightness of the last view %.3f; "
      "%zu of %zu vertices fitted (median %.0f views); residual %.4f (mesh normals %.4f); normal "
      "error %.2f° → %.2f°, radial RMS %.4f → %.4f; %.2f s\n",
      stats.exponent, stats.directional[0], stats.directional[1], stats.view_brightness.back(),
      stats.fitted, stats.vertices, stats.median_views, stats.rms_log_residual_fitted,
      stats.rms_log_residual_mesh, before.normal_deg, after.normal_deg, before.radial, after.radial,
      stats.seconds);
  // The law is recovered from the fused mesh's own normals (the albedo cancels), within the
  // 8-bit quantisation. (Its linear terms trade against the views' brightness: a tilt turns
  // m_x·c by a constant of the view, to first order. Only their sum is fitted.)
  EXPECT_NEAR(stats.exponent, kExponent, 0.1);
  EXPECT_LT(stats.rms_log_residual_mesh, 0.03);
  EXPECT_LT(stats.rms_log_residual_fitted, 0.01);
  ASSERT_EQ(stats.view_brightness.size(), scene.dataset.views.size());
  // ...and what is already right stays right.
  EXPECT_GT(stats.fitted, stats.vertices / 2);
  EXPECT_LT(after.normal_deg, before.normal_deg + 0.3);
  EXPECT_LT(after.radial, 0.1 * kPixel);
}

TEST(SeShading, NoisyStereoGetsTheNormalsTheImagesSay) {
  Scene scene = MakeScene();
  // Stereo-like depth noise: ±1 px per pixel, independent between views.
  std::uint32_t state = 12345;
  auto uniform = [&state] {
    state = state * 1664525u + 1013904223u;
    return static_cast<double>(state >> 8) / (1u << 24) - 0.5;
  };
  for (FloatImage& depth : scene.depths)
    for (float& z : depth.reshaped())
      if (std::isfinite(z)) z += static_cast<float>(2 * kPixel * uniform());
  const TriangleMesh fused = Fuse(scene);
  SeShadingStats stats;
  const TriangleMesh refined = RefineWithSeShading(fused, scene.dataset, {}, &stats);
  const SphereError before = ErrorOnTop(fused), after = ErrorOnTop(refined);
  std::printf(
      "noisy sphere: exponent %.3f; normal error %.2f° → %.2f°, radial RMS %.4f → %.4f; "
      "median normal change %.2f°\n",
      stats.exponent, before.normal_deg, after.normal_deg, before.radial, after.radial,
      stats.median_normal_change_deg);
  EXPECT_LT(after.normal_deg, 0.7 * before.normal_deg);
  EXPECT_LT(after.radial, before.radial + 0.05 * kPixel);
}

TEST(SeShading, NeedsSeImagesAndSaneSettings) {
  Scene scene = MakeScene();
  const TriangleMesh fused = Fuse(scene);
  for (View& view : scene.dataset.views) view.se.reset();
  EXPECT_THROW(RefineWithSeShading(fused, scene.dataset, {}), InputError);
  SeShadingOptions options;
  options.max_incidence_deg = 95;
  try {
    options.Check("se_shading.");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("se_shading.max_incidence_deg"), std::string::npos);
  }
  options = {};
  options.detail_wavelength = 0.5;
  EXPECT_THROW(options.Check(), InputError);
}

}  // namespace
}  // namespace semfield
