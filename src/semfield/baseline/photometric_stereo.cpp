#include "semfield/baseline/photometric_stereo.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Dense>

#include "semfield/baseline/frankot_chellappa.h"
#include "semfield/core/error.h"
#include "semfield/core/statistics.h"
#include "semfield/core/stopwatch.h"
#include "semfield/io/image_file.h"
#include "semfield/physics/detector.h"

namespace semfield {
namespace {

constexpr double kDegree = std::numbers::pi / 180;

double WrapDeg(double a) {
  a = std::fmod(a, 360.0);
  if (a <= -180) a += 360;
  if (a > 180) a -= 360;
  return a;
}

// The mean of the values between the `trim` and 1 − `trim` quantiles.
double TrimmedMean(std::vector<double> values, double trim) {
  std::sort(values.begin(), values.end());
  const auto skip = static_cast<std::size_t>(trim * static_cast<double>(values.size()));
  double sum = 0;
  for (std::size_t i = skip; i + skip < values.size(); ++i) sum += values[i];
  return sum / static_cast<double>(values.size() - 2 * skip);
}

// The columns of (RᵀR)⁻¹Rᵀ for the K × 3 rows R: v = Σ_i column_i·b_i is the least-squares
// solution of R·v = b. InputError when the rows do not determine a normal.
using Pseudoinverse = std::vector<Eigen::Vector3d>;
Pseudoinverse Solver(const std::vector<Eigen::Vector3d>& rows) {
  Eigen::Matrix3d RtR = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& row : rows) RtR += row * row.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  const Eigen::Vector3d eig = eigen.computeDirect(RtR, Eigen::EigenvaluesOnly).eigenvalues();
  if (rows.size() < 3 || !(eig[0] > 1e-6 * eig[2]))
    ThrowSettingError("segment_azimuths_deg",
                      "the segments do not determine a normal (photometric stereo needs at "
                      "least three segments at three or more independent azimuths)");
  const Eigen::Matrix3d inverse = RtR.inverse();
  Pseudoinverse out;
  for (const Eigen::Vector3d& row : rows) out.push_back(inverse * row);
  return out;
}

constexpr int kMostSegments = 8;

// Where the default detector is placed: at the files' working distance, unless it cannot sit
// there (not beyond its own plane, or a pinhole calibration's distance of many centimetres).
double DetectorWorkingDistance(std::optional<double> working_distance_mm) {
  const DetectorGeometry detector;
  return working_distance_mm && *working_distance_mm > detector.below_pole_piece_mm + 0.5 &&
                 *working_distance_mm <= 60
             ? *working_distance_mm
             : detector.working_distance_mm;
}

// The segment values of pixel (r, c) above their offsets, divided by the gains.
void Values(std::span<const FloatImage> segments, const SegmentResponse& response, Eigen::Index r,
            Eigen::Index c, double* b) {
  for (int i = 0; i < response.SegmentCount(); ++i)
    b[i] = (segments[i](r, c) - response.offsets[i]) / response.gains[i];
}

double MeanSignal(std::span<const FloatImage> segments, Eigen::Index r, Eigen::Index c) {
  double mean = 0;
  for (const FloatImage& s : segments) mean += s(r, c);
  return mean / static_cast<double>(segments.size());
}

ByteImage SignalMask(std::span<const FloatImage> segments, double min_signal) {
  const Eigen::Index H = segments[0].rows(), W = segments[0].cols();
  ByteImage mask = ByteImage::Zero(H, W);
  for (Eigen::Index r = 0; r < H; ++r)
    for (Eigen::Index c = 0; c < W; ++c) {
      const double mean = MeanSignal(segments, r, c);
      mask(r, c) = mean >= min_signal && mean > 0;
    }
  return mask;
}

// Σ over interior pixels of (div s)², (div s)(curl s), (curl s)² of a slope field in the
// image's (x right, y up) frame, central differences.
Eigen::Matrix2d DivergenceCurlMoments(const SlopeField& s, double pixel_x, double pixel_y) {
  const Eigen::Index H = s.kind.rows(), W = s.kind.cols();
  Eigen::Matrix2d M = Eigen::Matrix2d::Zero();
  for (Eigen::Index r = 1; r + 1 < H; ++r)
    for (Eigen::Index c = 1; c + 1 < W; ++c) {
      if (s.kind(r, c) != kSlope || s.kind(r, c - 1) != kSlope || s.kind(r, c + 1) != kSlope ||
          s.kind(r - 1, c) != kSlope || s.kind(r + 1, c) != kSlope)
        continue;
      const double dsx_dx = (s.slope_x(r, c + 1) - s.slope_x(r, c - 1)) / (2 * pixel_x);
      const double dsy_dx = (s.slope_y(r, c + 1) - s.slope_y(r, c - 1)) / (2 * pixel_x);
      // y up: the row below is lower.
      const double dsx_dy = (s.slope_x(r - 1, c) - s.slope_x(r + 1, c)) / (2 * pixel_y);
      const double dsy_dy = (s.slope_y(r - 1, c) - s.slope_y(r + 1, c)) / (2 * pixel_y);
      const double div = dsx_dx + dsy_dy, curl = dsy_dx - dsx_dy;
      M(0, 0) += div * div;
      M(0, 1) += div * curl;
      M(1, 1) += curl * curl;
    }
  M(1, 0) = M(0, 1);
  return M;
}

// The rows (ρ cos φ_i, ρ sin φ_i, 1) of equal segments at these azimuths (e the common factor).
std::vector<Eigen::Vector3d> EqualSegmentRows(double ratio,
                                              const std::vector<double>& azimuths_deg) {
  std::vector<Eigen::Vector3d> rows;
  for (double azimuth : azimuths_deg)
    rows.emplace_back(ratio * std::cos(azimuth * kDegree), ratio * std::sin(azimuth * kDegree),
                      1.0);
  return rows;
}

// The nearest layout a detector is built as, to these azimuths: Q1's azimuth and the
// handedness whose evenly spaced layout deviates least.
std::pair<double, int> NominalLayout(const std::vector<double>& azimuths_deg) {
  const int K = static_cast<int>(azimuths_deg.size());
  double best_deviation = std::numeric_limits<double>::infinity(), best_offset = 0;
  int best_handedness = 1;
  for (int handedness : {1, -1}) {
    double sx = 0, sy = 0;
    for (int i = 0; i < K; ++i) {
      const double o = (azimuths_deg[i] - handedness * i * 360.0 / K) * kDegree;
      sx += std::cos(o), sy += std::sin(o);
    }
    const double offset = std::atan2(sy, sx) / kDegree;
    double deviation = 0;
    for (int i = 0; i < K; ++i)
      deviation = std::max(
          deviation, std::abs(WrapDeg(azimuths_deg[i] - offset - handedness * i * 360.0 / K)));
    if (deviation < best_deviation)
      best_deviation = deviation, best_offset = offset, best_handedness = handedness;
  }
  return {WrapDeg(best_offset), best_handedness};
}

}  // namespace

void PhotometricStereoOptions::Check(std::string_view prefix) const {
  if (view < 0) ThrowSettingError(prefix, "view", "must be a 1-based view index (0: top view)");
  if (!std::isfinite(min_signal) || min_signal < 0 || min_signal >= 1)
    ThrowSettingError(prefix, "min_signal", "must be in [0, 1) (intensity)");
  if (!std::isfinite(max_slope) || max_slope <= 0)
    ThrowSettingError(prefix, "max_slope", "must be positive");
  if (!(max_misfit > 0))  // infinity: no pixel is taken as shadowed
    ThrowSettingError(prefix, "max_misfit", "must be positive (relative to the mean signal)");
  poisson.Check(std::string(prefix) + "poisson.");
  if (calibration) {
    calibration->parameters.Check();
    if (static_cast<int>(calibration->azimuths_deg.size()) !=
        calibration->parameters.SegmentCount())
      ThrowSettingError(prefix, "calibration",
                        calibration->source + ": its azimuths and parameters differ in number");
  }
}

BseParameters NominalBseParameters(const std::vector<double>& segment_azimuths_deg,
                                   std::optional<double> working_distance_mm) {
  DetectorGeometry detector;
  detector.segment_azimuths_deg = segment_azimuths_deg;
  detector.working_distance_mm = DetectorWorkingDistance(working_distance_mm);
  SimulatedBseOptions bse;
  double dark = 0;
  for (double c : bse.dark_offsets) dark += c;
  bse.dark_offsets = {dark / static_cast<double>(bse.dark_offsets.size())};
  bse.gains = {1.0};
  return SimulatedBseParameters(detector, bse);
}

SegmentResponse ResponseOf(const BseParameters& params, const std::vector<double>& azimuths_deg) {
  params.Check();
  const int K = params.SegmentCount();
  if (static_cast<int>(azimuths_deg.size()) != K)
    throw InputError("BSE response: " + std::to_string(K) + " parameter sets for " +
                     std::to_string(azimuths_deg.size()) + " segment azimuths");
  SegmentResponse out;
  for (int i = 0; i < K; ++i) {
    const double phi = azimuths_deg[i] * kDegree;
    out.rows.emplace_back(params.d[i] * std::cos(phi), params.d[i] * std::sin(phi), params.e[i]);
    out.offsets.push_back(params.c[i]);
    out.gains.push_back(1.0);
  }
  Solver(out.rows);  // throws for a layout that does not determine a normal
  return out;
}

ResponseCalibration SelfCalibrate(std::span<const FloatImage> segments, const ByteImage& mask,
                                  const std::vector<double>& azimuths_deg,
                                  std::optional<double> working_distance_mm) {
  const int K = static_cast<int>(segments.size());
  const BseParameters nominal = NominalBseParameters(azimuths_deg, working_distance_mm);
  ResponseCalibration out;
  out.working_distance_mm = DetectorWorkingDistance(working_distance_mm);
  out.ratio = nominal.d[0] / nominal.e[0];
  const double nominal_offset_ratio = nominal.c[0] / nominal.e[0];  // c/e
  const Eigen::Index H = mask.rows(), W = mask.cols();
  // A pixel in four of every image's 2 × 2 blocks is plenty for a handful of unknowns.
  const int stride = H * W > 200000 ? 2 : 1;

  // The offset first: the nominal detector's c/e, scaled to the image by its median pixel,
  // which faces the beam (its mean signal is e + c there; the segments' in-plane terms cancel).
  std::vector<double> means;
  for (Eigen::Index r = 0; r < H; r += stride)
    for (Eigen::Index c = 0; c < W; c += stride)
      if (mask(r, c)) means.push_back(MeanSignal(segments, r, c));
  out.samples = static_cast<std::int64_t>(means.size());
  const double e = means.empty() ? nominal.e[0] : Median(means) / (1 + nominal_offset_ratio);
  out.offset = e * nominal_offset_ratio;

  // Then the gains, which scale the signal above the offset (b = gain·(…) + c, SPEC §9): equal
  // segments read alike on average over a surface whose mean slope is zero (its border level:
  // a specimen on a level substrate, or seen whole). The mean, trimmed of a tenth at either
  // end against shadows, rather than the median, which assumes that the median normal faces
  // the beam (not so on a dome filling the field).
  std::vector<double> gains(K, 1.0);
  for (int round = 0; round < 3; ++round) {
    std::vector<std::vector<double>> ratios(K);
    for (Eigen::Index r = 0; r < H; r += stride)
      for (Eigen::Index c = 0; c < W; c += stride) {
        if (!mask(r, c)) continue;
        double mean = 0;
        for (int i = 0; i < K; ++i) mean += (segments[i](r, c) - out.offset) / gains[i] / K;
        if (!(mean > 0)) continue;
        for (int i = 0; i < K; ++i)
          ratios[i].push_back((segments[i](r, c) - out.offset) / gains[i] / mean);
      }
    if (ratios[0].empty()) break;
    double mean_gain = 0;
    for (int i = 0; i < K; ++i) mean_gain += (gains[i] *= TrimmedMean(ratios[i], 0.1)) / K;
    for (double& g : gains) g /= mean_gain;
  }
  out.response.rows = EqualSegmentRows(out.ratio, azimuths_deg);
  out.response.offsets.assign(K, out.offset);
  out.response.gains = gains;
  return out;
}

SlopeField EstimateSlopes(std::span<const FloatImage> segments, const SegmentResponse& response,
                          const PhotometricStereoOptions& options) {
  options.Check("photometric.");
  const int K = static_cast<int>(segments.size());
  if (K != response.SegmentCount() || K == 0)
    throw std::logic_error("EstimateSlopes: " + std::to_string(K) + " images for a model of " +
                           std::to_string(response.SegmentCount()) + " segments");
  const Eigen::Index H = segments[0].rows(), W = segments[0].cols();
  for (const FloatImage& s : segments)
    if (s.rows() != H || s.cols() != W)
      throw std::logic_error("EstimateSlopes: segment images differ in size");
  if (K > kMostSegments)
    throw InputError("photometric stereo: " + std::to_string(K) + " segments, at most " +
                     std::to_string(kMostSegments));
  const Pseudoinverse solve = Solver(response.rows);
  SlopeField out{FloatImage::Zero(H, W), FloatImage::Zero(H, W), ByteImage::Zero(H, W)};
  std::int64_t shadowed = 0;
#pragma omp parallel for schedule(static) reduction(+ : shadowed)
  for (Eigen::Index r = 0; r < H; ++r) {
    double b[kMostSegments];
    for (Eigen::Index c = 0; c < W; ++c) {
      const double mean = MeanSignal(segments, r, c);
      if (!(mean >= options.min_signal) || mean <= 0) continue;
      Values(segments, response, r, c, b);
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      for (int i = 0; i < K; ++i) v += solve[i] * b[i];
      double misfit = 0;
      for (int i = 0; i < K; ++i) misfit += std::pow(b[i] - response.rows[i].dot(v), 2);
      // Four segments and more: values no normal explains (a shadowed segment) are left out.
      if (K > 3 && std::sqrt(misfit / K) > options.max_misfit * mean) {
        out.kind(r, c) = kFill;
        ++shadowed;
        continue;
      }
      if (!(v.z() > 0)) {
        out.kind(r, c) = kFill;
        ++shadowed;
        continue;
      }
      Eigen::Vector2d s = -v.head<2>() / v.z();
      const double length = s.norm();
      if (length > options.max_slope) s *= options.max_slope / length;
      out.slope_x(r, c) = static_cast<float>(s.x());
      out.slope_y(r, c) = static_cast<float>(s.y());
      out.kind(r, c) = kSlope;
    }
  }
  out.shadowed = shadowed;
  return out;
}

std::vector<double> LayoutEstimate::AzimuthsDeg(int segments) const {
  std::vector<double> out;
  for (int i = 0; i < segments; ++i)
    out.push_back(WrapDeg(offset_deg + handedness * i * 360.0 / segments));
  return out;
}

LayoutEstimate EstimateLayout(std::span<const FloatImage> segments, const ByteImage& mask,
                              const std::vector<double>& nominal_azimuths_deg, double pixel_x,
                              double pixel_y, std::optional<double> working_distance_mm,
                              const PhotometricStereoOptions& options) {
  const int K = static_cast<int>(segments.size());
  LayoutEstimate out;
  std::tie(out.nominal_offset_deg, out.nominal_handedness) = NominalLayout(nominal_azimuths_deg);
  // The misfit test does not depend on the trial layout (every regular layout's rows span
  // the same space), so shadowed pixels are left out of every trial alike.
  double best_ratio = 2, other_ratio = 2, best_delta = 0;
  int best_handedness = 1;
  // The gains and the offset do not depend on the azimuths (equal segments): one calibration,
  // its rows set for each trial layout.
  const ResponseCalibration calibration =
      SelfCalibrate(segments, mask, LayoutEstimate{}.AzimuthsDeg(K), working_distance_mm);
  SegmentResponse response = calibration.response;
  for (int handedness : {1, -1}) {
    LayoutEstimate trial;
    trial.handedness = handedness;
    response.rows = EqualSegmentRows(calibration.ratio, trial.AzimuthsDeg(K));
    const SlopeField slopes = EstimateSlopes(segments, response, options);
    const Eigen::Matrix2d M = DivergenceCurlMoments(slopes, pixel_x, pixel_y);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(M);
    const double ratio =
        eigen.eigenvalues()[1] > 0 ? eigen.eigenvalues()[0] / eigen.eigenvalues()[1] : 1.0;
    // u = (sin δ, cos δ) minimises Σ(sin δ·D + cos δ·C)².
    const Eigen::Vector2d u = eigen.eigenvectors().col(0);
    const double delta = std::atan2(u[0], u[1]) / kDegree;
    if (ratio < best_ratio) {
      other_ratio = best_ratio;
      best_ratio = ratio, best_delta = delta, best_handedness = handedness;
    } else {
      other_ratio = ratio;
    }
  }
  out.handedness = best_handedness;
  out.curl_ratio = best_ratio;
  out.other_handedness_curl_ratio = other_ratio;
  // δ and δ + 180° leave the same curl: the nominal layout decides.
  const double a = WrapDeg(best_delta), b = WrapDeg(best_delta + 180);
  out.offset_deg =
      std::abs(WrapDeg(a - out.nominal_offset_deg)) <= std::abs(WrapDeg(b - out.nominal_offset_deg))
          ? a
          : b;
  out.determined = best_ratio <= 0.5 && best_ratio < 0.8 * other_ratio;
  return out;
}

int TopView(const Dataset& dataset) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const View& view : dataset.views)
    if (view.HasBse()) mean += view.camera.ViewDirection();
  if (mean.isZero()) throw InputError(dataset.root.string() + ": no view has BSE images");
  mean.normalize();
  int best = 0;
  double best_dot = -2;
  for (const View& view : dataset.views) {
    if (!view.HasBse()) continue;
    const double d = view.camera.ViewDirection().dot(mean);
    if (d > best_dot) best_dot = d, best = view.index;
  }
  return best;
}

PhotometricStereoResult PhotometricStereo(const Dataset& dataset,
                                          const PhotometricStereoOptions& options) {
  options.Check("photometric.");
  PhotometricStereoResult out;
  out.view = options.view ? options.view : TopView(dataset);
  const int views = static_cast<int>(dataset.views.size());
  if (out.view > views)
    ThrowSettingError("photometric.view", "view " + std::to_string(out.view) +
                                              " does not exist (the dataset has views 1–" +
                                              std::to_string(views) + ")");
  const View& view = dataset.views[out.view - 1];
  if (!view.HasBse())
    ThrowSettingError("photometric.view",
                      "view " + std::to_string(out.view) + " has no BSE segment images");
  if (options.calibration &&
      options.calibration->parameters.SegmentCount() != static_cast<int>(view.segments.size()))
    ThrowSettingError("photometric.calibration",
                      options.calibration->source + " is a model of " +
                          std::to_string(options.calibration->parameters.SegmentCount()) +
                          " segments; the view has " + std::to_string(view.segments.size()));
  const Camera& camera = view.camera;
  const int H = camera.height(), W = camera.width();
  // A view without coarse depth (one view of a segmented detector, imported with its
  // cameras only) has the stage's eucentric point, the world origin, as its only anchor.
  out.anchored_to_coarse_depth = view.HasDepth();
  const Eigen::Vector3d anchor_point =
      out.anchored_to_coarse_depth ? DatasetSceneBox(dataset).Centre() : Eigen::Vector3d::Zero();

  // Pixel size: an orthographic camera's own; a pinhole camera's at the scene box centre
  // (the view is then treated as orthographic at that scale).
  if (camera.projection() == Projection::kOrthographic) {
    out.pixel_size_x = camera.PixelSizeX();
    out.pixel_size_y = camera.PixelSizeY();
  } else {
    const double z = camera.Project(anchor_point).z();
    if (!(z > 0))
      throw InputError("view " + std::to_string(out.view) + ": the scene is behind the camera");
    out.pixel_size_x = z * camera.PixelSizeX();
    out.pixel_size_y = z * camera.PixelSizeY();
  }

  Stopwatch start;
  std::vector<FloatImage> segments;
  for (const ByteImage& image : view.segments) segments.push_back(PrepareBseImage(image));
  const ByteImage mask = SignalMask(segments, options.min_signal);
  const int K = static_cast<int>(segments.size());
  SegmentResponse response;
  if (options.calibration) {
    out.azimuths_deg = options.calibration->azimuths_deg;
    out.azimuth_source = "calibration";
    out.calibration_source = options.calibration->source;
    response = ResponseOf(options.calibration->parameters, out.azimuths_deg);
  } else {
    out.azimuths_deg = dataset.manifest.segment_azimuths_deg;
    out.azimuth_source = "dataset";
    if (options.estimate_azimuths &&
        dataset.manifest.segment_azimuths_source != AzimuthSource::kGiven) {
      out.layout = EstimateLayout(segments, mask, out.azimuths_deg, out.pixel_size_x,
                                  out.pixel_size_y, dataset.manifest.working_distance_mm, options);
      if (out.layout->determined) {
        out.azimuths_deg = out.layout->AzimuthsDeg(K);
        out.azimuth_source = "estimated";
      }
    }
    out.self_calibration =
        SelfCalibrate(segments, mask, out.azimuths_deg, dataset.manifest.working_distance_mm);
    response = out.self_calibration->response;
  }
  const SlopeField slopes = EstimateSlopes(segments, response, options);
  out.shadowed_pixels = slopes.shadowed;
  out.seconds_slopes = start.Seconds();

  start = Stopwatch();
  // Image rows run down, the §6 frame's y up: ∂h/∂row = −s_y·(pixel height).
  const FloatImage dh_dcol = slopes.slope_x * static_cast<float>(out.pixel_size_x);
  const FloatImage dh_drow = slopes.slope_y * static_cast<float>(-out.pixel_size_y);
  FloatImage height;
  if (options.integrator == SlopeIntegrator::kPoisson) {
    out.integration = IntegrateSlopes(dh_dcol, dh_drow, slopes.kind, options.poisson);
    height = std::move(out.integration.height);
    out.integration.height = {};
  } else {
    height = FrankotChellappa(dh_dcol, dh_drow);
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c)
        if (slopes.kind(r, c) == kNoSurface) height(r, c) = std::numeric_limits<float>::quiet_NaN();
  }
  RemoveForm(height, options.form, out.pixel_size_x, out.pixel_size_y);
  out.seconds_integration = start.Seconds();

  start = Stopwatch();
  // The integration leaves the height's offset free. It is anchored to the coarse depth of
  // the same view, as the neural reconstruction is: the median over pixels with a height and
  // depth of (coarse z-depth + h), h pointing toward the detector, i.e. along −z. The coarse
  // depth is part of the input, so this is a fair use of it, and the median keeps the coarse
  // geometry's holes and outliers from biasing it. Without coarse depth the median height
  // lies at the eucentric point's depth.
  // Each region the integration kept apart (split by pixels without signal) has its own free
  // offset: anchored by its own pixels where it has coarse depth, else by the view's median.
  const double eucentric_depth = camera.Project(anchor_point).z();
  const std::vector<int>& region = out.integration.region;  // empty: one region (Fourier)
  const int regions = std::max<int>(1, static_cast<int>(out.integration.regions));
  auto region_of = [&](int r, int c) {
    return region.empty() ? 0 : region[static_cast<std::size_t>(r) * W + c];
  };
  std::vector<double> anchors;
  std::vector<std::vector<double>> region_anchors(regions);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      out.pixels += 1;
      out.signal_pixels += slopes.kind(r, c) != kNoSurface;
      if (!std::isfinite(height(r, c))) continue;
      if (out.anchored_to_coarse_depth && !std::isfinite(view.depth(r, c))) continue;
      const double anchor =
          (out.anchored_to_coarse_depth ? view.depth(r, c) : eucentric_depth) + height(r, c);
      anchors.push_back(anchor);
      if (out.anchored_to_coarse_depth) region_anchors[region_of(r, c)].push_back(anchor);
    }
  if (anchors.empty())
    throw InputError(
        "view " + std::to_string(out.view) +
        (out.anchored_to_coarse_depth
             ? ": no pixel has both a BSE slope and coarse depth to anchor the height to"
             : ": no pixel has a BSE slope"));
  out.reference_depth = Median(anchors);
  std::vector<double> region_reference(regions, out.reference_depth);
  for (int k = 0; k < regions; ++k)
    if (!region_anchors[k].empty()) region_reference[k] = Median(region_anchors[k]);

  // The height field as a mesh: one vertex per pixel centre with a height, two triangles per
  // quad of such pixels, wound counter-clockwise seen from the camera (the surface faces it).
  out.height = FloatImage::Constant(H, W, std::numeric_limits<float>::quiet_NaN());
  std::vector<int> vertex(static_cast<std::size_t>(H) * W, -1);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      if (!std::isfinite(height(r, c))) continue;
      const double z = region_reference[region_of(r, c)] - height(r, c);
      if (!(z > 0)) continue;
      vertex[static_cast<std::size_t>(r) * W + c] = static_cast<int>(out.mesh.vertices.size());
      out.mesh.vertices.push_back(camera.BackProject(c + 0.5, r + 0.5, z));
      out.height(r, c) = static_cast<float>(out.reference_depth - z);
      ++out.mesh_pixels;
    }
  auto at = [&](int r, int c) { return vertex[static_cast<std::size_t>(r) * W + c]; };
  for (int r = 0; r + 1 < H; ++r)
    for (int c = 0; c + 1 < W; ++c) {
      // a b
      // d e   (camera x right, y down, z away: a→d→b turns toward the camera)
      const int a = at(r, c), b = at(r, c + 1), d = at(r + 1, c), e = at(r + 1, c + 1);
      if (a >= 0 && d >= 0 && b >= 0) out.mesh.triangles.emplace_back(a, d, b);
      if (b >= 0 && d >= 0 && e >= 0) out.mesh.triangles.emplace_back(b, d, e);
    }
  out.seconds_meshing = start.Seconds();
  if (out.mesh.Empty())
    throw InputError("view " + std::to_string(out.view) + ": the height field has no triangles");
  return out;
}

}  // namespace semfield
