// The whole simulator: poses, the written dataset and its truth, the procedural specimens.
#include "semfield/sim/simulate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/io/dataset.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/npz.h"
#include "semfield/sim/simulated_coarse.h"
#include "semfield/sim/specimens.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

TriangleMesh SmallSpecimen(ProceduralSpecimen kind) {
  SpecimenOptions options;
  options.sphere_subdivisions = 4;
  options.azimuth_segments = 64;
  options.scale = 0.3;
  return MakeSpecimen(kind, options);
}

TEST(Simulate, PosesHaveTheRequestedTiltsAndCentreTheSpecimen) {
  const TriangleMesh specimen = SmallSpecimen(ProceduralSpecimen::kSiC);
  const Eigen::Vector3d centre = SpecimenBounds(specimen).center();
  for (Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
    SimulationOptions options;
    options.projection = projection;
    const std::vector<Camera> cameras = SimulationCameras(specimen, options);
    const std::vector<StagePose> plan = PlanStagePoses({});
    ASSERT_EQ(cameras.size(), 37u);
    for (size_t v = 0; v < cameras.size(); ++v) {
      const Eigen::Vector3d beam = cameras[v].ViewDirection();
      EXPECT_NEAR(std::acos(-beam.z()) / kDegree, std::abs(plan[v].tilt_deg), 1e-9);
      if (plan[v].axis == TiltAxis::kX) {
        EXPECT_NEAR(beam.x(), 0, 1e-12);
      }
      if (plan[v].axis == TiltAxis::kY) {
        EXPECT_NEAR(beam.y(), 0, 1e-12);
      }
      const Eigen::Vector3d p = cameras[v].Project(centre);
      EXPECT_NEAR(p.x(), 512, 1e-6);
      EXPECT_NEAR(p.y(), 384, 1e-6);
      EXPECT_GT(p.z(), 0);
    }
  }
  SimulationOptions custom;
  custom.views = {{TiltAxis::kX, 12}, {TiltAxis::kNone, 0}};
  const std::vector<Camera> cameras = SimulationCameras(specimen, custom);
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_NEAR(std::acos(-cameras[0].ViewDirection().z()) / kDegree, 12, 1e-9);
}

// The NFH-SEM reference code builds perspective rays for every view from view 001's intrinsic
// matrix: from the camera centre −Rᵀt along Rᵀ·K₀⁻¹[u v 1]ᵀ. A pinhole dataset's views share
// one K, so it reads them as we do; an orthographic K holds the pixel size (fx = 1 / pixel),
// which it takes for a focal length of a pixel or so: rays fanning out over nearly 180°.
// Only `--projection pinhole` datasets are for the reference code (docs/simulator.md).
TEST(Simulate, OnlyPinholeDatasetsAreReadableByTheReferenceCode) {
  const TriangleMesh specimen = SmallSpecimen(ProceduralSpecimen::kSiC);
  for (Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
    SimulationOptions options;
    options.projection = projection;
    options.width = 64;
    options.height = 48;
    const std::vector<Camera> cameras = SimulationCameras(specimen, options);
    const Eigen::Matrix3d K0_inverse = cameras.front().K().inverse();
    double worst = 0;
    for (const Camera& camera : cameras)
      for (const auto& [u, v] : {std::pair{0.5, 0.5}, {63.5, 0.5}, {0.5, 47.5}, {63.5, 47.5}}) {
        const Eigen::Vector3d reference =
            (camera.R().transpose() * K0_inverse * Eigen::Vector3d(u, v, 1)).normalized();
        const double cos = std::clamp(reference.dot(camera.PixelRay(u, v).direction), -1.0, 1.0);
        worst = std::max(worst, std::acos(cos));
      }
    if (projection == Projection::kPinhole)
      EXPECT_LT(worst, 1e-6);  // acos near 1 resolves ~1e−8
    else
      EXPECT_GT(worst, 60 * kDegree);
  }
}

TEST(Simulate, WritesADatasetWhoseTruthAgreesWithItsMesh) {
  testing::TempDir dir;
  const TriangleMesh specimen = SmallSpecimen(ProceduralSpecimen::kWoodpile);
  SimulationOptions options;
  options.width = 64;
  options.height = 48;
  options.stage.tilt_min_deg = -10;
  options.stage.tilt_max_deg = 10;
  options.stage.tilt_step_deg = 10;
  options.shadow_rays_per_segment = 16;
  options.coarse.voxel_um = 0.3;
  options.specimen_class = SpecimenClass::kTPL;
  int progress_calls = 0;
  const SimulationSummary summary =
      Simulate(specimen, options, dir.path(), [&](int, int) { ++progress_calls; });
  EXPECT_EQ(summary.views, 5);
  EXPECT_EQ(progress_calls, 5);

  const Dataset dataset = ReadDataset(dir.path());
  ASSERT_EQ(dataset.views.size(), 5u);
  EXPECT_EQ(dataset.SegmentCount(), 4);
  EXPECT_EQ(dataset.Width(), 64);
  EXPECT_EQ(dataset.manifest.truth, "truth");
  EXPECT_EQ(dataset.manifest.specimen, SpecimenClass::kTPL);
  EXPECT_DOUBLE_EQ(*dataset.manifest.um_per_unit, 1.0);
  EXPECT_NEAR(*dataset.manifest.pixel_size_um, summary.pixel_size_um, 1e-12);
  EXPECT_TRUE(dataset.views[0].se.has_value());

  // Ray casting the written truth mesh (substrate square included, no analytic plane)
  // reproduces the written depth maps.
  const TriangleMesh truth_mesh = ReadMesh(dir / "truth/mesh.ply");
  const RayCaster truth(truth_mesh, false);
  const double box = SpecimenBounds(specimen).sizes().maxCoeff();
  int coarse_valid = 0, coarse_close = 0;
  for (const View& view : dataset.views) {
    const NpzArchive archive = ReadNpz(dir / "truth" / (ViewFileStem(view.index) + ".npz"));
    const FloatImage depth = ToFloatImage(archive.at("depth_map"), "depth_map");
    EXPECT_EQ(archive.at("normal_map").shape, (std::vector<std::int64_t>{48, 64, 3}));
    EXPECT_EQ(archive.at("shadow_map").shape, (std::vector<std::int64_t>{4, 48, 64}));
    for (int r = 0; r < 48; ++r)
      for (int c = 0; c < 64; ++c) {
        const Ray ray = view.camera.PixelCentreRay(c, r);
        const RayHit hit = truth.Intersect(ray);
        ASSERT_TRUE(hit.Hit());
        const double z = view.camera.WorldToCamera(ray.At(hit.t)).z();
        EXPECT_NEAR(depth(r, c), z, 1e-4 * box)
            << "view " << view.index << " pixel " << c << "," << r;
        if (std::isfinite(view.depth(r, c))) {
          ++coarse_valid;
          coarse_close += std::abs(view.depth(r, c) - z) < 3.0;
        }
      }
  }
  // The coarse geometry covers the field and stays near the truth, but not on it.
  EXPECT_GT(coarse_valid, 0.9 * 5 * 48 * 64);
  EXPECT_GT(coarse_close, 0.8 * coarse_valid);
  EXPECT_FALSE(ReadMesh(dir / "truth/coarse_mesh.ply").Empty());
  EXPECT_FALSE(ReadMesh(dir / "truth/visible_mesh.ply").Empty());
  EXPECT_TRUE(std::filesystem::exists(dir / "truth/bse_parameters.json"));
}

TEST(Simulate, ThreeSegmentDetector) {
  testing::TempDir dir;
  SimulationOptions options;
  options.width = 32;
  options.height = 24;
  options.views = {{TiltAxis::kNone, 0}};
  options.detector_type = DetectorType::k3Q;
  options.detector.segment_azimuths_deg = {90, 210, 330};
  options.shadow_rays_per_segment = 4;
  options.se_images = false;
  Simulate(SmallSpecimen(ProceduralSpecimen::kPollen), options, dir.path());
  const Dataset dataset = ReadDataset(dir.path());
  EXPECT_EQ(dataset.SegmentCount(), 3);
  EXPECT_EQ(dataset.views[0].segments.size(), 3u);
  EXPECT_FALSE(dataset.views[0].se.has_value());
  options.detector.segment_azimuths_deg = {90, 210, 330, 0};
  EXPECT_THROW(options.Check(), InputError);
}

// Area of the triangles whose centroid lies on the specimen's part (inside its bounds,
// above the substrate), as the hole cutting counts it.
double SpecimenPartArea(const TriangleMesh& mesh, const Eigen::AlignedBox3d& bounds) {
  double area = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]],
                          &c = mesh.vertices[t[2]];
    const Eigen::Vector3d centroid = (a + b + c) / 3;
    if (bounds.exteriorDistance(centroid) == 0 && centroid.z() > 0.5)
      area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

TEST(CoarseGeometry, HoleFractionCutsAtLeastThatShareOfTheSpecimen) {
  const TriangleMesh specimen = SmallSpecimen(ProceduralSpecimen::kTerrace);
  const RayCaster truth(specimen, true);
  const Eigen::AlignedBox3d bounds = SpecimenBounds(specimen);
  Eigen::AlignedBox3d region = bounds;
  region.min() -= Eigen::Vector3d::Constant(4);
  region.max() += Eigen::Vector3d::Constant(4);
  SimulatedCoarseOptions options;
  options.hole_radius_um = 1.0;
  const double whole =
      SpecimenPartArea(SimulateCoarseGeometry(truth, region, bounds, options, 7), bounds);
  options.hole_fraction = 0.1;
  const double holed =
      SpecimenPartArea(SimulateCoarseGeometry(truth, region, bounds, options, 7), bounds);
  ASSERT_GT(whole, 0);
  const double cut = 1 - holed / whole;
  EXPECT_GE(cut, 0.1);
  EXPECT_LT(cut, 0.15);  // the last hole overshoots by at most about one hole's area
  options.hole_fraction = 1.0;
  EXPECT_THROW(options.Check(), InputError);
}

// A closed box with outward (counter-clockwise) triangles, appended to `mesh`.
void AddBox(TriangleMesh& mesh, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const int base = static_cast<int>(mesh.vertices.size());
  for (int k = 0; k < 8; ++k)  // corner k: x from bit 0, y from bit 1, z from bit 2
    mesh.vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(),
                               k & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.triangles.emplace_back(base + q[0], base + q[1], base + q[2]);
    mesh.triangles.emplace_back(base + q[0], base + q[2], base + q[3]);
  }
}

// Parts that only touch (a block standing on another, as a CAD export of several bodies
// has them) are one solid: the coarse surface runs over the top of the stack and down its
// sides, with nothing at the faces where they touch. Counting one of two coincident faces
// left the lower block empty and the upper one floating.
// Parts that only touch (a block standing on another, as a CAD export of several bodies
// has them) are one solid: the coarse surface runs over the top of the stack and down its
// sides, with nothing at the faces where they touch, whichever part the mesh lists first.
// Counting one of two coincident faces left the lower block empty when it was the upper
// block's bottom.
class TouchingParts : public ::testing::TestWithParam<bool> {};

TEST_P(TouchingParts, AreOneSolidInTheCoarseGeometry) {
  TriangleMesh stack;
  const bool lower_first = GetParam();
  if (lower_first) AddBox(stack, {-6, -6, -0.1}, {6, 6, 4});
  AddBox(stack, {-3, -3, 4}, {3, 3, 10});
  if (!lower_first) AddBox(stack, {-6, -6, -0.1}, {6, 6, 4});
  const RayCaster truth(stack, true);
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-6, -6, -0.1), Eigen::Vector3d(6, 6, 10));
  Eigen::AlignedBox3d region = bounds;
  region.min() -= Eigen::Vector3d::Constant(3);
  region.max() += Eigen::Vector3d::Constant(3);
  SimulatedCoarseOptions options;
  options.blur_um = 0.4;
  options.noise_amplitude_um = 0;
  const RayCaster coarse(SimulateCoarseGeometry(truth, region, bounds, options, 1), false);
  // The points where a ray crosses the coarse surface, up to t_max.
  auto crossings = [&](const Ray& ray, double t_max) {
    std::vector<Eigen::Vector3d> points;
    for (RayHit hit = coarse.Intersect(ray, 0, t_max); hit.Hit();
         hit = coarse.Intersect(ray, hit.t + 1e-4, t_max))
      points.push_back(ray.At(hit.t));
    return points;
  };
  // Down the middle: the stack's top, then only the grid's floor below the substrate.
  const auto down = crossings({{0.3, 0.2, 20}, {0, 0, -1}}, 40);
  ASSERT_FALSE(down.empty());
  EXPECT_NEAR(down.front().z(), 10, 0.5);
  for (std::size_t k = 1; k < down.size(); ++k)
    EXPECT_LT(down[k].z(), 0) << "a surface at z " << down[k].z();
  // Across the lower block, halfway up: its two sides and nothing between them.
  const auto across = crossings({{-12, 0.2, 2}, {1, 0, 0}}, 24);
  ASSERT_EQ(across.size(), 2u);
  EXPECT_NEAR(across[0].x(), -6, 0.5);
  EXPECT_NEAR(across[1].x(), 6, 0.5);
}

INSTANTIATE_TEST_SUITE_P(CoarseGeometry, TouchingParts, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "LowerFirst" : "UpperFirst"; });

TEST(Specimens, AreClosedManifoldsOfTheAdvertisedSizeOnTheSubstrate) {
  struct Expected {
    ProceduralSpecimen kind;
    double lo, hi;  // µm, largest horizontal extent at scale 1
  };
  for (const Expected& e :
       {Expected{ProceduralSpecimen::kTerrace, 59, 61},
        Expected{ProceduralSpecimen::kWoodpile, 47, 49},
        Expected{ProceduralSpecimen::kPollen, 40, 48}, Expected{ProceduralSpecimen::kSiC, 35, 60},
        Expected{ProceduralSpecimen::kKnot, 49, 53},
        Expected{ProceduralSpecimen::kMushroom, 27.5, 28.5},
        Expected{ProceduralSpecimen::kBridge, 37.9, 38.1},
        Expected{ProceduralSpecimen::kWall, 35.9, 36.1},
        Expected{ProceduralSpecimen::kPlate, 43.9, 44.1}}) {
    SpecimenOptions options;
    options.sphere_subdivisions = 5;
    options.azimuth_segments = 128;
    const TriangleMesh mesh = MakeSpecimen(e.kind, options);
    EXPECT_NO_THROW(CheckMesh(mesh, std::string(ToString(e.kind))));
    EXPECT_NO_THROW(RequireManifoldEdges(mesh, std::string(ToString(e.kind))));
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& v : mesh.vertices) box.extend(v);
    const double extent = box.sizes().head<2>().maxCoeff();
    EXPECT_GE(extent, e.lo) << ToString(e.kind);
    EXPECT_LE(extent, e.hi) << ToString(e.kind);
    EXPECT_LT(box.min().z(), 0) << ToString(e.kind);  // reaches into the substrate
    EXPECT_GT(box.min().z(), -0.2 * extent) << ToString(e.kind);
    // Closed: every edge is used exactly twice, once in each direction.
    std::map<std::pair<int, int>, int> edges;
    for (const Eigen::Vector3i& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
    for (const auto& [edge, count] : edges) {
      ASSERT_EQ(count, 1) << ToString(e.kind);
      ASSERT_EQ(edges.count({edge.second, edge.first}), 1u) << ToString(e.kind);
    }
    // Outward: positive enclosed volume.
    double volume = 0;
    for (const Eigen::Vector3i& t : mesh.triangles)
      volume += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]])) / 6;
    EXPECT_GT(volume, 0) << ToString(e.kind);
  }
  EXPECT_THROW(ParseEnum<ProceduralSpecimen>("lucy"), InputError);
}

TEST(Specimens, MeshFilesArePlacedOnTheSubstrateInMicrometres) {
  TriangleMesh tetra;
  tetra.vertices = {{0, 0, 0}, {1e-3, 0, 0}, {0, 1e-3, 0}, {0, 0, 1e-3}};  // in mm
  tetra.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const TriangleMesh placed = PlaceOnSubstrate(tetra, 1000.0, "tetra");
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : placed.vertices) box.extend(v);
  EXPECT_NEAR(box.sizes().x(), 1.0, 1e-12);
  EXPECT_NEAR(box.center().x(), 0.0, 1e-12);
  EXPECT_LT(box.min().z(), 0);
  EXPECT_GT(box.min().z(), -0.01);
  // Read as µm, the 1 nm tetrahedron is implausible: the message points at the unit.
  try {
    PlaceOnSubstrate(tetra, 1.0, "tetra.obj");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unit"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace semfield
