#include "semfield/baseline/photometric_stereo.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>

#include "semfield/baseline/frankot_chellappa.h"
#include "semfield/core/error.h"
#include "semfield/core/stage.h"
#include "semfield/core/stopwatch.h"
#include "semfield/io/image_file.h"
#include "semfield/physics/detector.h"

namespace semfield {
namespace {}  // namespace

void PhotometricStereoOptions::Check(std::string_view prefix) const {
  if (view < 0) ThrowSettingError(prefix, "view", "must be a 1-based view index (0: top view)");
  if (!std::isfinite(min_signal) || min_signal < 0 || min_signal >= 1)
    ThrowSettingError(prefix, "min_signal", "must be in [0, 1) (intensity)");
  if (!std::isfinite(max_slope) || max_slope <= 0)
    ThrowSettingError(prefix, "max_slope", "must be positive");
}

BseParameters NominalBseParameters(const std::vector<double>& segment_azimuths_deg) {
  DetectorGeometry detector;
  detector.segment_azimuths_deg = segment_azimuths_deg;
  SimulatedBseOptions bse;
  double dark = 0;
  for (double c : bse.dark_offsets) dark += c;
  bse.dark_offsets = {dark / static_cast<double>(bse.dark_offsets.size())};
  bse.gains = {1.0};
  return SimulatedBseParameters(detector, bse);
}

BseLinearisation LineariseBseResponse(const BseForwardModel& model, const BseParameters& params) {
  params.Check();
  const int K = model.SegmentCount();
  if (params.SegmentCount() != K)
    throw InputError("BSE linearisation: " + std::to_string(params.SegmentCount()) +
                     " parameter sets for " + std::to_string(K) + " segments");
  // The untilted camera: its §6 frame is the world frame, so a world normal is m itself.
  const Eigen::Matrix3d R = UntiltedRotation();
  const Eigen::Vector3d flat(0, 0, 1);
  std::vector<double> F(K);
  std::vector<Eigen::Vector2d> dF_ds(K);
  double mean = 0;
  Eigen::Vector2d dmean_ds = Eigen::Vector2d::Zero();
  for (int i = 0; i < K; ++i) {
    Eigen::Vector3d dF_dn;
    F[i] = model.Evaluate(params, i, flat, R, &dF_dn);
    // n ∝ (−s_x, −s_y, 1): ∂n/∂s_x = (−1, 0, 0), ∂n/∂s_y = (0, −1, 0) at s = 0.
    dF_ds[i] = -dF_dn.head<2>();
    mean += F[i] / K;
    dmean_ds += dF_ds[i] / K;
  }
  if (!(mean > 0)) throw InputError("BSE linearisation: the flat surface gives no signal");
  BseLinearisation out;
  Eigen::Matrix<double, Eigen::Dynamic, 2> A(K, 2);
  for (int i = 0; i < K; ++i) {
    out.flat.push_back(F[i] / mean);
    out.slope_gain.push_back((dF_ds[i] * mean - F[i] * dmean_ds) / (mean * mean));
    A.row(i) = out.slope_gain.back().transpose();
    out.gain += out.slope_gain.back().norm() / K;
  }
  const Eigen::Matrix2d AtA = A.transpose() * A;
  const Eigen::Vector2d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(AtA).eigenvalues();
  if (!(eig[0] > 1e-6 * eig[1]))
    ThrowSettingError("segment_azimuths_deg",
                      "the segments do not constrain both slope components (photometric stereo "
                      "needs at least three segments at two or more independent azimuths)");
  out.solve = AtA.inverse() * A.transpose();
  return out;
}

SlopeField EstimateSlopes(std::span<const FloatImage> segments, const BseLinearisation& model,
                          const PhotometricStereoOptions& options) {
  options.Check("photometric.");
  const int K = static_cast<int>(segments.size());
  if (K != model.SegmentCount() || K == 0)
    throw std::logic_error("EstimateSlopes: " + std::to_string(K) + " images for a model of " +
                           std::to_string(model.SegmentCount()) + " segments");
  const Eigen::Index H = segments[0].rows(), W = segments[0].cols();
  for (const FloatImage& s : segments)
    if (s.rows() != H || s.cols() != W)
      throw std::logic_error("EstimateSlopes: segment images differ in size");
  SlopeField out{FloatImage::Zero(H, W), FloatImage::Zero(H, W), ByteImage::Zero(H, W)};
#pragma omp parallel for schedule(static)
  for (Eigen::Index row = 0; row < H; ++row) {
    Eigen::VectorXd residual(K);
    for (Eigen::Index col = 0; col < W; ++col) {
      double mean = 0;
      for (int i = 0; i < K; ++i) mean += segments[i](row, col) / K;
      if (!(mean >= options.min_signal) || mean <= 0) continue;
      for (int i = 0; i < K; ++i) residual[i] = segments[i](row, col) / mean - model.flat[i];
      Eigen::Vector2d s = model.solve * residual;
      const double length = s.norm();
      if (length > options.max_slope) s *= options.max_slope / length;
      out.slope_x(row, col) = static_cast<float>(s.x());
      out.slope_y(row, col) = static_cast<float>(s.y());
      out.signal(row, col) = 1;
    }
  }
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
                      "view " + std::to_string(out.view) + " is depth-only (it has no BSE images)");
  const Camera& camera = view.camera;
  const int H = camera.height(), W = camera.width();
  // A view without coarse depth (one view of a segmented detector, imported with its
  // cameras only) has the stage's eucentric point, the world origin, as its only anchor.
  out.anchored_to_coarse_depth = view.HasDepth();
  const Eigen::Vector3d anchor_point =
      out.anchored_to_coarse_depth ? DatasetSceneBox(dataset).Centre() : Eigen::Vector3d::Zero();

  Stopwatch start;
  std::vector<FloatImage> segments;
  for (const ByteImage& image : view.segments) segments.push_back(PrepareBseImage(image));
  const BseForwardModel model(dataset.manifest.segment_azimuths_deg);
  const BseLinearisation linear =
      LineariseBseResponse(model, NominalBseParameters(dataset.manifest.segment_azimuths_deg));
  out.gain = linear.gain;
  const SlopeField slopes = EstimateSlopes(segments, linear, options);
  out.seconds_slopes = start.Seconds();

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

  start = Stopwatch();
  // Image rows run down, the §6 frame's y up: ∂h/∂row = −s_y·(pixel height).
  const FloatImage dh_dcol = slopes.slope_x * static_cast<float>(out.pixel_size_x);
  const FloatImage dh_drow = slopes.slope_y * static_cast<float>(-out.pixel_size_y);
  const FloatImage height = FrankotChellappa(dh_dcol, dh_drow);
  out.seconds_integration = start.Seconds();

  start = Stopwatch();
  // The integration leaves the height's offset free. It is anchored to the coarse depth of
  // the same view, as the neural reconstruction is: the median over pixels with signal and
  // depth of (coarse z-depth + h), h pointing toward the detector, i.e. along −z. The coarse
  // depth is part of the input, so this is a fair use of it, and the median keeps the coarse
  // geometry's holes and outliers from biasing it. Without coarse depth the median height
  // lies at the eucentric point's depth.
  const double eucentric_depth = camera.Project(anchor_point).z();
  std::vector<double> anchors;
  auto usable = [&](int r, int c) {
    return slopes.signal(r, c) &&
           (!out.anchored_to_coarse_depth || std::isfinite(view.depth(r, c)));
  };
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      out.pixels += 1;
      out.signal_pixels += slopes.signal(r, c);
      if (usable(r, c))
        anchors.push_back((out.anchored_to_coarse_depth ? view.depth(r, c) : eucentric_depth) +
                          height(r, c));
    }
  if (anchors.empty())
    throw InputError(
        "view " + std::to_string(out.view) +
        (out.anchored_to_coarse_depth
             ? ": no pixel has both BSE signal and coarse depth to anchor the height to"
             : ": no pixel has BSE signal"));
  std::nth_element(anchors.begin(), anchors.begin() + anchors.size() / 2, anchors.end());
  out.reference_depth = anchors[anchors.size() / 2];

  // The height field as a mesh: one vertex per usable pixel centre, two triangles per quad of
  // usable pixels, wound counter-clockwise seen from the camera (the surface faces it).
  out.height = FloatImage::Constant(H, W, std::numeric_limits<float>::quiet_NaN());
  std::vector<int> vertex(static_cast<std::size_t>(H) * W, -1);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const double z = out.reference_depth - height(r, c);
      if (!usable(r, c) || !(z > 0)) continue;
      vertex[static_cast<std::size_t>(r) * W + c] = static_cast<int>(out.mesh.vertices.size());
      out.mesh.vertices.push_back(camera.BackProject(c + 0.5, r + 0.5, z));
      out.height(r, c) = height(r, c);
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
