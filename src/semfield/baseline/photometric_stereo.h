#pragma once
// Single-view BSE photometric stereo (SPEC §11, docs/baselines.md "One view of a segmented
// detector"): the surface slopes of one view from its K ≥ 3 segment images, integrated to a
// height field and triangulated. It needs no other view and no coarse geometry: what the
// segments' azimuths, gains and offsets are, it finds in the images themselves.
//
// The model. In the §6 camera frame (x right, y up in the image, z toward the detector), with
// g ≡ 1, segment i sees b_i = d_i·(m_x cos φ_i + m_y sin φ_i) + e_i·m_z + c_i: linear in the
// unit normal m. Per pixel, the K values give v ∝ m by least squares (3 unknowns; for 4Q one
// equation to spare, which finds a shadowed segment), and the slope of the height field
// h(x, y) toward the detector is s = ∇h = −(v_x, v_y)/v_z.
//
// What sets the slope scale, without a hand-tuned factor: the physics of the §6 model for
// the default detector. The ratio ρ = d/e is the Lambertian response of its polar range
// (physics/detector.h, SegmentLambertianResponse) at the working distance the files record
// (the manifest's working_distance_mm), the offset c is the default dark level
// relative to e (c/e), scaled to the image by its median pixel, and the contrast setting (a
// common scale) cancels in s. The segments' relative gains are equalised so that the image's
// mean slope is zero (a level substrate, or a particle seen whole). An earlier
// multi-view reconstruction of the same detector gives Φ itself (`calibration`, its
// bse_parameters.json), which replaces all of these.
//
// The azimuths. A rotation of the layout by δ rotates every slope by δ; only the true one
// leaves the field integrable (curl-free): with D = div s₀, C = curl s₀ of the slopes at the
// trial layout, curl s(δ) = sin δ·D + cos δ·C, and δ minimises Σ(sin δ·D + cos δ·C)², the
// smaller eigenvector of a 2 × 2 matrix. The handedness (Q1→Q2 counter-clockwise or not) is
// the one whose best δ leaves less curl. What remains is δ + 180°: the same images show the
// relief inverted (a pit for a bump) with the layout turned half a turn. One view cannot tell
// them apart; it is resolved by the detector's nominal layout (SPEC §1, or the user's),
// which must be right within ±90°.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "semfield/baseline/surface_integration.h"
#include "semfield/core/enum_names.h"
#include "semfield/core/form_removal.h"
#include "semfield/core/image.h"
#include "semfield/core/triangle_mesh.h"
#include "semfield/io/dataset.h"
#include "semfield/physics/bse_model.h"

namespace semfield {

enum class SlopeIntegrator {
  kPoisson,  // masked least squares (surface_integration.h): borders and holes as they are
  kFourier,  // Frankot–Chellappa on the mirrored field: masked pixels count as flat
};
template <>
struct EnumNames<SlopeIntegrator> {
  static constexpr std::string_view kWhat = "integration";
  static constexpr EnumName<SlopeIntegrator> kNames[] = {{SlopeIntegrator::kPoisson, "poisson"},
                                                         {SlopeIntegrator::kFourier, "fourier"}};
};

// A detector model from an earlier reconstruction of the same detector (its
// bse_parameters.json): Φ per segment and the azimuths it was learned at. The images must
// have been taken at the same brightness and contrast.
struct DetectorCalibration {
  BseParameters parameters;
  std::vector<double> azimuths_deg;
  std::string source;  // the file, for the record
};

struct PhotometricStereoOptions {
  int view = 0;  // 1-based view index; 0: the top view (TopView below)
  // A pixel whose mean segment intensity (0..1, after the SPEC §2 blur) is below this has no
  // signal (nothing backscatters there) and is dropped.
  double min_signal = 0.02;
  // Slopes are clipped to this length: the §6 model holds for θ < 60° only (tan 60° = √3).
  double max_slope = 1.7320508075688772;
  // With four segments or more, a pixel whose values no normal explains within this RMS
  // (relative to its mean signal) has a shadowed segment and is left out; the integration
  // bridges it. The 8-bit noise after the SPEC §2 blur is about 0.5 % of a mid-grey.
  double max_misfit = 0.04;
  // Estimate the layout's rotation and handedness from the image when the dataset's azimuths
  // are not the user's (AzimuthSource::kGiven) and no calibration gives them.
  bool estimate_azimuths = true;
  std::optional<DetectorCalibration> calibration;
  SlopeIntegrator integrator = SlopeIntegrator::kPoisson;
  SlopeIntegrationOptions poisson;
  FormRemoval form = FormRemoval::kNone;  // subtracted from the height before meshing

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

// The per-pixel model (b_i − offset_i)/gain_i = row_i · v with v ∝ m (SPEC §6 frame).
struct SegmentResponse {
  std::vector<Eigen::Vector3d> rows;  // (d_i cos φ_i, d_i sin φ_i, e_i), up to one factor
  std::vector<double> offsets;        // c_i
  std::vector<double> gains;          // relative gains the images are divided by

  int SegmentCount() const { return static_cast<int>(rows.size()); }
};

// Φ of a nominal detector at these azimuths: the default DetectorGeometry (at this working
// distance, when it is known and the geometry allows it) and SimulatedBseOptions
// (brightness), the mean of the default dark offsets and equal gains.
BseParameters NominalBseParameters(const std::vector<double>& segment_azimuths_deg,
                                   std::optional<double> working_distance_mm = {});
// The response of Φ at these azimuths (p ignored: g ≡ 1). InputError when the segments do not
// determine a normal (fewer than three independent rows, e.g. two opposite segments).
SegmentResponse ResponseOf(const BseParameters& params, const std::vector<double>& azimuths_deg);

// What the image told about the detector (SelfCalibrate).
struct ResponseCalibration {
  SegmentResponse response;
  double working_distance_mm = 0;  // the geometry's
  double ratio = 0;                // ρ = d/e of the default geometry at that working distance
  double offset = 0;               // c in the image's intensity units: the default c/e times its e
  std::int64_t samples = 0;
};

// Offset and gains from the segment images' pixels where `mask` is set, at these azimuths:
// the offset the default c/e of the image's median signal, the gains so that the segments'
// signals above it agree on average (a zero mean slope).
ResponseCalibration SelfCalibrate(std::span<const FloatImage> segments, const ByteImage& mask,
                                  const std::vector<double>& azimuths_deg,
                                  std::optional<double> working_distance_mm = {});

struct SlopeField {
  FloatImage slope_x, slope_y;  // ∂h/∂x (image right), ∂h/∂y (image up); 0 where masked
  // PixelKind (surface_integration.h) per pixel: kSlope, kFill where it has signal but its
  // segments fit no normal (a shadowed segment, K ≥ 4), kNoSurface where it has no signal.
  ByteImage kind;
  std::int64_t shadowed = 0;  // kFill pixels
};

// Per-pixel slopes from K preprocessed segment images (SPEC §2: blurred, [0, 1]; io/image.h
// PrepareBseImage).
SlopeField EstimateSlopes(std::span<const FloatImage> segments, const SegmentResponse& response,
                          const PhotometricStereoOptions& options);

// The layout of the segments (φ_i = offset + handedness·i·360°/K) from one view's images.
struct LayoutEstimate {
  double offset_deg = 0;  // azimuth of Q1, (−180, 180]
  int handedness = 1;     // +1: Q1→Q2 counter-clockwise
  // Σcurl² left at the best δ over Σcurl² at the worst: 0 for an integrable field, 1 for no
  // information (noise alone); for each handedness.
  double curl_ratio = 1, other_handedness_curl_ratio = 1;
  bool determined = false;        // curl_ratio ≤ 0.5 and the handedness is clear
  double nominal_offset_deg = 0;  // the layout the 180° ambiguity was resolved with
  int nominal_handedness = 1;     //
  std::vector<double> AzimuthsDeg(int segments) const;
};

// `nominal`: the azimuths the detector is believed to have (resolves δ + 180°); the slopes
// as `options` (min_signal, max_slope, max_misfit) estimate them.
LayoutEstimate EstimateLayout(std::span<const FloatImage> segments, const ByteImage& mask,
                              const std::vector<double>& nominal_azimuths_deg, double pixel_x,
                              double pixel_y, std::optional<double> working_distance_mm = {},
                              const PhotometricStereoOptions& options = {});

// The view whose viewing direction is closest to the mean of all BSE views' directions: the
// untilted view of a symmetric tilt series (view 10 of the SPEC §1 plan). The mean rather
// than world "down", which a Metashape frame does not define. Throws if no view has BSE.
int TopView(const Dataset& dataset);

struct PhotometricStereoResult {
  TriangleMesh mesh;  // world, scene units, facing the camera
  int view = 0;       // 1-based
  FloatImage height;  // toward the detector, scene units, relative to `reference_depth`; NaN
                      // where dropped
  double reference_depth = 0;  // z-depth of h = 0
  // Anchored to the view's coarse depth; false: to the world origin (no coarse depth).
  bool anchored_to_coarse_depth = true;
  double pixel_size_x = 0, pixel_size_y = 0;            // scene units (pinhole: at the box centre)
  std::vector<double> azimuths_deg;                     // used
  std::string azimuth_source;                           // "dataset", "estimated", "calibration"
  std::optional<LayoutEstimate> layout;                 // when estimated
  std::optional<ResponseCalibration> self_calibration;  // when not from a calibration file
  std::string calibration_source;                       // the file, when from one
  IntegratedHeight integration;                         // Poisson's numbers (kPoisson)
  std::int64_t pixels = 0, signal_pixels = 0, mesh_pixels = 0, shadowed_pixels = 0;
  double seconds_slopes = 0, seconds_integration = 0, seconds_meshing = 0;
};

// The whole method on one view of `dataset` (which must have BSE images there).
PhotometricStereoResult PhotometricStereo(const Dataset& dataset,
                                          const PhotometricStereoOptions& options);

}  // namespace semfield
