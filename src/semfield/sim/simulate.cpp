#include "semfield/sim/simulate.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <future>
#include <memory>
#include <numbers>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/core/stopwatch.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/npz.h"
#include "semfield/sim/specimens.h"
#include "semfield/sim/view_synthesis.h"

namespace semfield {

namespace fs = std::filesystem;

void SimulationOptions::Check(std::string_view prefix) const {
  if (width < 1 || height < 1) ThrowSettingError(prefix, "size", "image size must be positive");
  if (!bse_images && !se_images)
    ThrowSettingError(prefix, "bse_images",
                      "an acquisition without BSE segments needs its SE images (se_images)");
  if (!std::isfinite(pixel_size_um) || pixel_size_um < 0)
    ThrowSettingError(prefix, "pixel_size_um", "must be >= 0 (0: automatic)");
  if (!(fill_fraction > 0) || fill_fraction > 1)
    ThrowSettingError(prefix, "fill_fraction", "must lie in (0, 1]");
  if (!(pinhole_distance_widths > 1) || !std::isfinite(pinhole_distance_widths))
    ThrowSettingError(prefix, "pinhole_distance_widths", "must be > 1");
  stage.Check(std::string(prefix) + "stage.");
  for (const ViewTilt& v : views)
    if (!std::isfinite(v.tilt_deg) || std::abs(v.tilt_deg) > 90)
      ThrowSettingError(prefix, "views", "tilts must lie within [-90, 90] degrees");
  detector.Check(std::string(prefix) + "detector.");
  if (detector.SegmentCount() != SegmentCount(detector_type))
    ThrowSettingError(prefix, "segment_azimuths_deg",
                      std::to_string(detector.SegmentCount()) + " azimuths for a " +
                          std::string(ToString(detector_type)) + " detector");
  bse.Check(std::string(prefix) + "bse.");
  if (shadow_rays_per_segment < 1) ThrowSettingError(prefix, "shadow_rays", "must be >= 1");
  if (!std::isfinite(bse_noise_sigma) || bse_noise_sigma < 0)
    ThrowSettingError(prefix, "bse_noise_sigma", "must be >= 0");
  se.Check(std::string(prefix) + "se.");
  coarse.Check(std::string(prefix) + "coarse.");
}

namespace {

double BoundingRadius(const Eigen::AlignedBox3d& box) { return 0.5 * box.sizes().norm(); }

double FieldHalfDiagonal(const SimulationOptions& o, double pixel) {
  return 0.5 * std::hypot(o.width, o.height) * pixel;
}

// The square that stands for the substrate in the truth mesh: larger than any view sees.
TriangleMesh SubstrateSquare(const Eigen::Vector3d& centre, double half) {
  TriangleMesh square;
  for (int c = 0; c < 4; ++c)
    square.vertices.emplace_back(centre.x() + (c & 1 ? half : -half),
                                 centre.y() + (c & 2 ? half : -half), 0.0);
  square.triangles = {{0, 1, 3}, {0, 3, 2}};
  return square;
}

NpyArray Float32Array(std::vector<std::int64_t> shape, const std::vector<const FloatImage*>& planes,
                      bool interleave) {
  NpyArray array;
  array.type = NpyType::kFloat32;
  array.shape = std::move(shape);
  const size_t plane = planes.front()->size();
  std::vector<float> values(plane * planes.size());
  for (size_t p = 0; p < planes.size(); ++p)
    for (size_t i = 0; i < plane; ++i)
      values[interleave ? i * planes.size() + p : p * plane + i] = planes[p]->data()[i];
  array.data.resize(values.size() * sizeof(float));
  std::memcpy(array.data.data(), values.data(), array.data.size());
  return array;
}

nlohmann::json ParametersJson(const BseParameters& params, const DetectorGeometry& detector) {
  const LambertianResponse lambert = SegmentLambertianResponse(detector);
  return {{"segment_azimuths_deg", detector.segment_azimuths_deg},
          {"c", params.c},
          {"d", params.d},
          {"e", params.e},
          {"p", params.p},
          {"model", "F_i = d_i g(θ) sin θ cos(φ − φ_i) + e_i g(θ) cos θ + c_i (SPEC §6)"},
          {"lambertian_D", lambert.D},
          {"lambertian_E", lambert.E},
          {"detector",
           {{"inner_radius_mm", detector.inner_radius_mm},
            {"outer_radius_mm", detector.outer_radius_mm},
            {"below_pole_piece_mm", detector.below_pole_piece_mm},
            {"working_distance_mm", detector.working_distance_mm},
            {"gap_deg", detector.gap_deg},
            {"polar_min_deg", detector.PolarMinRad() * 180 / std::numbers::pi},
            {"polar_max_deg", detector.PolarMaxRad() * 180 / std::numbers::pi},
            {"azimuth_width_deg", detector.AzimuthWidthRad() * 180 / std::numbers::pi}}}};
}

}  // namespace

double SimulationPixelSize(const TriangleMesh& specimen, const SimulationOptions& options) {
  if (options.pixel_size_um > 0) return options.pixel_size_um;
  const double radius = BoundingRadius(SpecimenBounds(specimen));
  return 2 * radius / (options.fill_fraction * std::min(options.width, options.height));
}

std::vector<Camera> SimulationCameras(const TriangleMesh& specimen,
                                      const SimulationOptions& options) {
  options.Check();
  if (specimen.Empty()) throw InputError("specimen mesh has no triangles");
  const Eigen::AlignedBox3d bounds = SpecimenBounds(specimen);
  const double pixel = SimulationPixelSize(specimen, options);
  const double radius = BoundingRadius(bounds);
  StagePlanOptions stage = options.stage;
  stage.rotation_centre = bounds.center();
  // Orthographic rays start on the plane z_c = 0: keep it clear of the specimen and of the
  // substrate anywhere in the field.
  stage.distance = options.projection == Projection::kOrthographic
                       ? 4 * radius + 2 * FieldHalfDiagonal(options, pixel)
                       : options.pinhole_distance_widths * options.width * pixel;
  std::vector<StagePose> poses;
  if (options.views.empty()) {
    poses = PlanStagePoses(stage);
  } else {
    for (const ViewTilt& v : options.views) {
      const Eigen::Vector3d axis =
          v.axis == TiltAxis::kY ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
      StagePose pose;
      pose.R = UntiltedRotation() *
               Eigen::AngleAxisd(
                   v.axis == TiltAxis::kNone ? 0.0 : v.tilt_deg * std::numbers::pi / 180, axis)
                   .toRotationMatrix();
      pose.t = -pose.R * stage.rotation_centre + Eigen::Vector3d(0, 0, stage.distance);
      poses.push_back(pose);
    }
  }
  std::vector<Camera> cameras;
  for (const StagePose& pose : poses) {
    Eigen::Matrix3d K = OrthographicIntrinsics(pixel, options.width, options.height);
    if (options.projection == Projection::kPinhole) K(0, 0) = K(1, 1) = stage.distance / pixel;
    cameras.emplace_back(options.projection, K, pose.R, pose.t, options.width, options.height);
  }
  return cameras;
}

SimulationSummary Simulate(const TriangleMesh& specimen, const SimulationOptions& options,
                           const fs::path& output, const SimulationProgress& progress) {
  options.Check();
  CheckMesh(specimen, "specimen");
  Stopwatch start;
  SimulationSummary summary;
  const std::vector<Camera> cameras = SimulationCameras(specimen, options);
  const Eigen::AlignedBox3d bounds = SpecimenBounds(specimen);
  const double pixel = SimulationPixelSize(specimen, options);
  const double field = FieldHalfDiagonal(options, pixel);
  summary.views = static_cast<int>(cameras.size());
  summary.pixel_size_um = pixel;
  summary.triangles = specimen.triangles.size();

  const RayCaster scene(specimen, options.substrate);
  summary.seconds_scene = start.Seconds();

  // The coarse surface covers the field of the untilted view (and the specimen), from
  // below the substrate to above the specimen, with room for the blur and the noise.
  start = Stopwatch();
  const double pad = 3 * options.coarse.blur_um + 4 * options.coarse.noise_amplitude_um + 1;
  const Eigen::Vector3d centre = bounds.center();
  const double lateral = std::max(field, 0.5 * bounds.sizes().head<2>().maxCoeff() + pad);
  const Eigen::AlignedBox3d region(
      Eigen::Vector3d(centre.x() - lateral, centre.y() - lateral,
                      options.substrate ? -pad : bounds.min().z() - pad),
      Eigen::Vector3d(centre.x() + lateral, centre.y() + lateral, bounds.max().z() + pad));
  const TriangleMesh coarse_mesh =
      SimulateCoarseGeometry(scene, region, bounds, options.coarse, options.seed ^ 0xC0A55EULL);
  summary.coarse_triangles = coarse_mesh.triangles.size();
  const RayCaster coarse(coarse_mesh, false);
  summary.seconds_coarse = start.Seconds();

  ViewRenderOptions render;
  render.detector = options.detector;
  render.bse = SimulatedBseParameters(options.detector, options.bse);
  render.shadow_rays_per_segment = options.shadow_rays_per_segment;
  render.shadow_early_out = options.shadow_early_out;
  render.bse_noise_sigma = options.bse_noise_sigma;
  render.se_image = options.se_images;
  render.bse_images = options.bse_images;
  render.se = options.se;
  render.seed = options.seed;
  render.shadow_offset_um = 1e-5 * std::max(BoundingRadius(bounds), field) + 1e-4;

  Dataset dataset;
  dataset.manifest.name = options.name;
  dataset.manifest.projection = options.projection;
  if (options.projection == Projection::kOrthographic) dataset.manifest.pixel_size_um = pixel;
  dataset.manifest.working_distance_mm = options.detector.working_distance_mm;
  dataset.manifest.um_per_unit = 1.0;
  dataset.manifest.detector = options.detector_type;
  dataset.manifest.segment_azimuths_deg = options.detector.segment_azimuths_deg;
  dataset.manifest.segment_azimuths_source = AzimuthSource::kGiven;  // the simulator's truth
  dataset.manifest.specimen = options.specimen_class;
  dataset.manifest.se_images = options.se_images;
  dataset.manifest.truth = "truth";

  std::vector<std::atomic<std::uint8_t>> visible(specimen.triangles.size());
  const TruthFolder truth_files(output / *dataset.manifest.truth);
  const int segments = options.bse_images ? options.detector.SegmentCount() : 0;
  // Each view's truth archive is compressed and written on a second thread while the next
  // view renders (one in flight), so the serial zlib work does not add to the wall time.
  std::future<void> writing;
  for (size_t v = 0; v < cameras.size(); ++v) {
    const int index = static_cast<int>(v) + 1;
    start = Stopwatch();
    ViewTruth truth = RenderView(scene, cameras[v], index, render, &visible);
    CoarseDepth depth = RenderCoarseDepth(coarse, cameras[v]);
    summary.seconds_views += start.Seconds();

    start = Stopwatch();
    const std::int64_t H = options.height, W = options.width;
    auto archive = std::make_shared<NpzArchive>();
    (*archive)["depth_map"] = FromFloatImage(truth.depth);
    (*archive)["normal_map"] =
        Float32Array({H, W, 3}, {&truth.normal_x, &truth.normal_y, &truth.normal_z}, true);
    std::vector<const FloatImage*> shadows;
    for (const FloatImage& s : truth.shadow) shadows.push_back(&s);
    if (segments > 0) (*archive)["shadow_map"] = Float32Array({segments, H, W}, shadows, false);
    if (writing.valid()) writing.get();  // rethrows a failed write
    writing = std::async(std::launch::async, [archive, path = truth_files.view_maps(index)] {
      WriteNpz(path, *archive);
    });
    dataset.views.push_back(View{index, cameras[v], std::move(depth.depth),
                                 std::move(depth.confidence), std::move(truth.segments),
                                 std::move(truth.se)});
    summary.seconds_writing += start.Seconds();
    if (progress) progress(index, summary.views);
  }
  if (writing.valid()) writing.get();

  start = Stopwatch();
  WriteDataset(dataset, output);
  const Eigen::Vector3d square_centre(centre.x(), centre.y(), 0);
  const double square_half = 2 * field + BoundingRadius(bounds);
  const TriangleMesh square = SubstrateSquare(square_centre, square_half);
  TriangleMesh seen;
  seen.vertices = specimen.vertices;
  for (size_t t = 0; t < specimen.triangles.size(); ++t)
    if (visible[t].load(std::memory_order_relaxed)) seen.triangles.push_back(specimen.triangles[t]);
  WriteMesh(truth_files.mesh(), options.substrate ? Joined(specimen, square) : specimen);
  WriteMesh(truth_files.visible_mesh(), options.substrate ? Joined(seen, square) : seen);
  WriteMesh(truth_files.coarse_mesh(), coarse_mesh);
  WriteTextAtomically(truth_files.bse_parameters(),
                      ParametersJson(render.bse, options.detector).dump(2) + "\n");
  const nlohmann::json settings = {{"seed", options.seed},
                                   {"views", summary.views},
                                   {"width", options.width},
                                   {"height", options.height},
                                   {"projection", ToString(options.projection)},
                                   {"pixel_size_um", pixel},
                                   {"um_per_unit", 1.0},
                                   {"substrate", options.substrate},
                                   {"rotation_centre", {centre.x(), centre.y(), centre.z()}},
                                   {"shadow_rays_per_segment", options.shadow_rays_per_segment},
                                   {"shadow_early_out", options.shadow_early_out},
                                   {"bse_noise_sigma", options.bse_noise_sigma},
                                   {"coarse",
                                    {{"voxel_um", options.coarse.voxel_um},
                                     {"blur_um", options.coarse.blur_um},
                                     {"noise_amplitude_um", options.coarse.noise_amplitude_um},
                                     {"noise_wavelength_um", options.coarse.noise_wavelength_um},
                                     {"holes", options.coarse.holes},
                                     {"hole_fraction", options.coarse.hole_fraction},
                                     {"hole_radius_um", options.coarse.hole_radius_um}}},
                                   {"se",
                                    {{"gain", options.se.gain},
                                     {"exponent", options.se.exponent},
                                     {"max_tilt_deg", options.se.max_tilt_deg},
                                     {"edge_gain", options.se.edge_gain},
                                     {"side_gain", options.se.side_gain},
                                     {"texture_amplitude", options.se.texture_amplitude},
                                     {"texture_wavelength_um", options.se.texture_wavelength_um},
                                     {"noise_sigma", options.se.noise_sigma}}},
                                   {"specimen_triangles", summary.triangles},
                                   {"coarse_triangles", summary.coarse_triangles}};
  WriteTextAtomically(truth_files.simulation_record(), settings.dump(2) + "\n");
  summary.seconds_writing += start.Seconds();
  return summary;
}

}  // namespace semfield
