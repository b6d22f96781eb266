#include "semfield/baseline/tsdf_fusion.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <utility>

#include <gtest/gtest.h>
#include <omp.h>
#include <Eigen/Geometry>

#include "semfield/core/error.h"
#include "semfield/core/stage.h"
#include "semfield/mesh/mesh_ops.h"

namespace semfield {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadius = 1.0;  // sphere at the origin
constexpr int kSize = 120;       // pixels per side
constexpr double kPixel = 0.03;  // scene units (orthographic)

// Stage poses about both axes from −90° to 90° in 45° steps, and the same cameras turned
// upside down (seeing the sphere from below): 18 views that together see all of it.
std::vector<Camera> SphereCameras(Projection projection) {
  StagePlanOptions plan;
  plan.tilt_min_deg = -90;
  plan.tilt_max_deg = 90;
  plan.tilt_step_deg = 45;
  plan.distance = 20;
  const Eigen::Matrix3d flip = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  // Pinhole: the same field of view at the sphere's centre.
  const double f = projection == Projection::kPinhole ? plan.distance / kPixel : 1.0 / kPixel;
  Eigen::Matrix3d K;
  K << f, 0, kSize / 2.0, 0, f, kSize / 2.0, 0, 0, 1;
  std::vector<Camera> cameras;
  for (const StagePose& pose : PlanStagePoses(plan))
    for (const Eigen::Matrix3d& R : {pose.R, Eigen::Matrix3d(pose.R * flip)})
      cameras.emplace_back(projection, K, R, Eigen::Vector3d(0, 0, plan.distance), kSize, kSize);
  return cameras;
}

// Analytic z-depth of the sphere, NaN where the ray misses it.
FloatImage SphereDepth(const Camera& camera) {
  FloatImage depth(kSize, kSize);
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) {
      const Ray ray = camera.PixelCentreRay(c, r);
      const double b = ray.origin.dot(ray.direction);
      const double disc = b * b - (ray.origin.squaredNorm() - kRadius * kRadius);
      depth(r, c) =
          disc < 0 ? std::nanf("")
                   : static_cast<float>(camera.WorldToCamera(ray.At(-b - std::sqrt(disc))).z());
    }
  return depth;
}

struct SphereScene {
  std::vector<Camera> cameras;
  std::vector<FloatImage> depths;
  std::vector<TsdfView> Views() const {
    std::vector<TsdfView> views;
    for (std::size_t i = 0; i < cameras.size(); ++i)
      views.push_back({&cameras[i], &depths[i], nullptr});
    return views;
  }
};

SphereScene MakeSphereScene(Projection projection) {
  SphereScene s;
  s.cameras = SphereCameras(projection);
  for (const Camera& c : s.cameras) s.depths.push_back(SphereDepth(c));
  return s;
}

const SceneBox kBox{Eigen::Vector3d::Constant(-1.5), Eigen::Vector3d::Constant(1.5)};

// Edges used by exactly one triangle: the rims of holes.
int BoundaryEdges(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> uses;
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(t[k], t[(k + 1) % 3])];
  int boundary = 0;
  for (const auto& [edge, n] : uses) boundary += n == 1;
  return boundary;
}

TEST(TsdfFusion, DepthMapsOfASphereFuseToTheSphere) {
  for (Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
    const SphereScene scene = MakeSphereScene(projection);
    TsdfOptions options;
    options.voxel_size = 0.03;
    TsdfStats stats;
    const TriangleMesh mesh = FuseDepthMaps(scene.Views(), kBox, options, &stats);
    ASSERT_FALSE(mesh.Empty());
    double worst = 0, mean = 0;
    for (const Eigen::Vector3d& v : mesh.vertices) {
      const double d = std::abs(v.norm() - kRadius);
      worst = std::max(worst, d);
      mean += d / mesh.vertices.size();
    }
    const double area = SurfaceArea(mesh), volume = SignedVolume(mesh);
    std::printf(
        "%s sphere: %zu triangles, vertex distance mean %.4f max %.4f (voxel %.3f), area %+.2f %%, "
        "volume %+.2f %%, %lld blocks, %.2f s\n",
        std::string(ToString(projection)).c_str(), mesh.triangles.size(), mean, worst,
        stats.voxel_size, 100 * (area / (4 * kPi) - 1), 100 * (volume / (4 * kPi / 3) - 1),
        static_cast<long long>(stats.active_blocks),
        stats.seconds_activation + stats.seconds_fusion + stats.seconds_meshing);
    EXPECT_EQ(stats.voxel_size, 0.03);
    EXPECT_NEAR(stats.truncation_distance, 0.12, 1e-12);
    EXPECT_LT(worst, stats.voxel_size);
    EXPECT_LT(mean, 0.2 * stats.voxel_size);
    EXPECT_NEAR(area, 4 * kPi, 0.02 * 4 * kPi);
    EXPECT_NEAR(volume, 4 * kPi / 3, 0.02 * 4 * kPi / 3);  // > 0: outward normals
    EXPECT_EQ(BoundaryEdges(mesh), 0);                     // closed: every part is seen
  }
}

TEST(TsdfFusion, AHoleInOneViewIsFilledByTheOthers) {
  SphereScene scene = MakeSphereScene(Projection::kOrthographic);
  // The untilted view looks straight down at the sphere's top: cut out a disc of radius 0.4
  // around the top point.
  std::size_t down = 0;
  while (scene.cameras[down].ViewDirection().z() > -0.999) ++down;
  FloatImage& top = scene.depths[down];
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c)
      if (std::hypot(c + 0.5 - kSize / 2.0, r + 0.5 - kSize / 2.0) * kPixel < 0.4)
        top(r, c) = std::nanf("");
  TsdfOptions options;
  options.voxel_size = 0.03;
  const TriangleMesh mesh = FuseDepthMaps(scene.Views(), kBox, options);
  EXPECT_EQ(BoundaryEdges(mesh), 0);
  EXPECT_NEAR(SurfaceArea(mesh), 4 * kPi, 0.02 * 4 * kPi);
  double nearest_to_top = 1e9;
  for (const Eigen::Vector3d& v : mesh.vertices)
    nearest_to_top = std::min(nearest_to_top, (v - Eigen::Vector3d(0, 0, kRadius)).norm());
  EXPECT_LT(nearest_to_top, 0.03);

  // Seen only by that view, the hole stays a hole: the mesh ends at the unknown voxels.
  const std::vector<TsdfView> only{{&scene.cameras[down], &scene.depths[down], nullptr}};
  const TriangleMesh cap = FuseDepthMaps(only, kBox, options);
  ASSERT_FALSE(cap.Empty());
  double highest = -1e9;
  for (const Eigen::Vector3d& v : cap.vertices) highest = std::max(highest, v.z());
  EXPECT_LT(highest, std::sqrt(1 - 0.35 * 0.35));
  EXPECT_GT(BoundaryEdges(cap), 0);
}

TEST(TsdfFusion, ResultDoesNotDependOnTheThreadCount) {
  const SphereScene scene = MakeSphereScene(Projection::kOrthographic);
  TsdfOptions options;
  options.voxel_size = 0.06;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const TriangleMesh a = FuseDepthMaps(scene.Views(), kBox, options);
  omp_set_num_threads(std::max(threads, 2));
  const TriangleMesh b = FuseDepthMaps(scene.Views(), kBox, options);
  omp_set_num_threads(threads);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) ASSERT_EQ(a.vertices[i], b.vertices[i]);
  for (std::size_t i = 0; i < a.triangles.size(); ++i) ASSERT_EQ(a.triangles[i], b.triangles[i]);
}

TEST(TsdfFusion, AutomaticVoxelAndBadSettings) {
  const SphereScene scene = MakeSphereScene(Projection::kOrthographic);
  // The pixel (0.03) is coarser than 3/512 of the box.
  EXPECT_NEAR(AutomaticVoxelSize(scene.Views(), kBox), kPixel, 1e-12);
  const SceneBox wide{Eigen::Vector3d::Constant(-10), Eigen::Vector3d::Constant(10)};
  EXPECT_NEAR(AutomaticVoxelSize(scene.Views(), wide), 20.0 / 512, 1e-12);
  auto message = [&](TsdfOptions options) {
    try {
      FuseDepthMaps(scene.Views(), kBox, options);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  TsdfOptions bad;
  bad.voxel_size = -1;
  EXPECT_NE(message(bad).find("tsdf.voxel_size"), std::string::npos);
  bad.voxel_size = 1e-5;  // 300 000 voxels per side
  EXPECT_NE(message(bad).find("tsdf.voxel_size"), std::string::npos);
  bad.voxel_size = 0;
  bad.truncation = 0.5;
  EXPECT_NE(message(bad).find("tsdf.truncation"), std::string::npos);
  EXPECT_THROW(FuseDepthMaps({}, kBox, {}), InputError);
}

}  // namespace
}  // namespace semfield
