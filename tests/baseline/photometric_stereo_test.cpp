#include "semfield/baseline/photometric_stereo.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/baseline/frankot_chellappa.h"
#include "semfield/core/error.h"
#include "semfield/core/stage.h"
#include "semfield/io/image_file.h"
#include "semfield/physics/detector.h"

namespace semfield {
namespace {

// A relief on the plane z = 0 in scene units, seen by an orthographic camera looking straight
// down: a Gaussian bump and a gentle tilt. World x is image right, world y image up.
struct Relief {
  double amplitude = 3.0, sigma = 5.0, x0 = 2.0, y0 = -1.5, tilt_x = 0.08, tilt_y = -0.05;
  double Bump(double x, double y) const {
    return amplitude * std::exp(-((x - x0) * (x - x0) + (y - y0) * (y - y0)) / (2 * sigma * sigma));
  }
  double Height(double x, double y) const { return Bump(x, y) + tilt_x * x + tilt_y * y; }
  Eigen::Vector2d Slope(double x, double y) const {
    const double b = Bump(x, y);
    return {-(x - x0) / (sigma * sigma) * b + tilt_x, -(y - y0) / (sigma * sigma) * b + tilt_y};
  }
};

constexpr int kWidth = 96, kHeight = 72;
constexpr double kPixel = 0.25;     // scene units
constexpr double kDistance = 50.0;  // camera plane above the substrate

Camera TopCamera() {
  return Camera(Projection::kOrthographic, OrthographicIntrinsics(kPixel, kWidth, kHeight),
                UntiltedRotation(), Eigen::Vector3d(0, 0, kDistance), kWidth, kHeight);
}

// The segment images the §6 model gives for the relief's analytic normals, 8-bit; the depth
// map is the relief's exact z-depth.
View RenderRelief(const Relief& relief, const std::vector<double>& azimuths,
                  const BseParameters& params) {
  const Camera camera = TopCamera();
  const BseForwardModel model(azimuths);
  View view{1, camera, FloatImage(kHeight, kWidth), FloatImage::Ones(kHeight, kWidth), {}, {}};
  std::vector<FloatImage> shaded(azimuths.size(), FloatImage(kHeight, kWidth));
  for (int r = 0; r < kHeight; ++r)
    for (int c = 0; c < kWidth; ++c) {
      const Eigen::Vector3d p = camera.BackProject(c + 0.5, r + 0.5, kDistance);
      const Eigen::Vector2d s = relief.Slope(p.x(), p.y());
      const Eigen::Vector3d n(-s.x(), -s.y(), 1.0);
      for (std::size_t i = 0; i < azimuths.size(); ++i)
        shaded[i](r, c) =
            static_cast<float>(model.Evaluate(params, static_cast<int>(i), n, camera.R()));
      view.depth(r, c) = static_cast<float>(kDistance - relief.Height(p.x(), p.y()));
    }
  for (const FloatImage& s : shaded) view.segments.push_back(ToByteImage(s));
  return view;
}

struct SlopeErrors {
  double rms = 0, max_true = 0;
};

// Slope error over the pixels at least 2 px from the border (the 3×3 blur reflects there).
SlopeErrors CompareSlopes(const SlopeField& slopes, const Relief& relief) {
  const Camera camera = TopCamera();
  SlopeErrors e;
  int n = 0;
  for (int r = 2; r < kHeight - 2; ++r)
    for (int c = 2; c < kWidth - 2; ++c) {
      const Eigen::Vector3d p = camera.BackProject(c + 0.5, r + 0.5, kDistance);
      const Eigen::Vector2d truth = relief.Slope(p.x(), p.y());
      const Eigen::Vector2d got(slopes.slope_x(r, c), slopes.slope_y(r, c));
      e.rms += (got - truth).squaredNorm();
      e.max_true = std::max(e.max_true, truth.norm());
      ++n;
    }
  e.rms = std::sqrt(e.rms / n);
  return e;
}

TEST(BseLinearisation, HasTheGainOfTheLambertianDetectorAndPointsTowardTheSegments) {
  for (const auto& azimuths : {DefaultSegmentAzimuthsDeg(DetectorType::k4Q),
                               DefaultSegmentAzimuthsDeg(DetectorType::k3Q)}) {
    const BseParameters params = NominalBseParameters(azimuths);
    const BseLinearisation lin = LineariseBseResponse(BseForwardModel(azimuths), params);
    ASSERT_EQ(lin.SegmentCount(), static_cast<int>(azimuths.size()));
    // Equal segments: k = d/(c + e) and A_i = −k·(cos φ_i, sin φ_i): a slope rising away
    // from segment i tilts the surface toward it, which brightens it.
    const double k = params.d[0] / (params.c[0] + params.e[0]);
    EXPECT_NEAR(lin.gain, k, 1e-9);
    for (std::size_t i = 0; i < azimuths.size(); ++i) {
      const double phi = azimuths[i] * std::numbers::pi / 180;
      EXPECT_NEAR(lin.flat[i], 1.0, 1e-12);
      EXPECT_NEAR(lin.slope_gain[i].x(), -k * std::cos(phi), 1e-9);
      EXPECT_NEAR(lin.slope_gain[i].y(), -k * std::sin(phi), 1e-9);
    }
    std::printf("%zu segments: k = %.4f (d %.4f, e %.4f, c %.4f)\n", azimuths.size(), k,
                params.d[0], params.e[0], params.c[0]);
  }
  // Two opposite segments cannot give both slope components.
  const std::vector<double> opposite{0.0, 180.0};
  EXPECT_THROW(LineariseBseResponse(BseForwardModel(opposite), NominalBseParameters(opposite)),
               InputError);
}

TEST(PhotometricStereo, RecoversSlopesAndHeightOfARenderedRelief4QAnd3Q) {
  const Relief relief;
  for (DetectorType type : {DetectorType::k4Q, DetectorType::k3Q}) {
    const std::vector<double> azimuths = DefaultSegmentAzimuthsDeg(type);
    const BseParameters params = NominalBseParameters(azimuths);
    const View view = RenderRelief(relief, azimuths, params);

    std::vector<FloatImage> segments;
    for (const ByteImage& b : view.segments) segments.push_back(PrepareBseImage(b));
    const BseLinearisation lin = LineariseBseResponse(BseForwardModel(azimuths), params);
    const SlopeField slopes = EstimateSlopes(segments, lin, {});
    EXPECT_EQ(slopes.signal.cast<int>().sum(), kWidth * kHeight);
    const SlopeErrors e = CompareSlopes(slopes, relief);

    Dataset dataset;
    dataset.manifest.projection = Projection::kOrthographic;
    dataset.manifest.detector = type;
    dataset.manifest.segment_azimuths_deg = azimuths;
    dataset.views.push_back(view);
    const PhotometricStereoResult result = PhotometricStereo(dataset, {});
    EXPECT_EQ(result.view, 1);
    EXPECT_EQ(result.mesh_pixels, kWidth * kHeight);
    EXPECT_EQ(result.mesh.triangles.size(), 2u * (kWidth - 1) * (kHeight - 1));
    // Heights: the mesh's vertices against the relief, anchored by the exact depth.
    double rms = 0, bias = 0, relief_range = 0;
    for (const Eigen::Vector3d& v : result.mesh.vertices) {
      const double d = v.z() - relief.Height(v.x(), v.y());
      rms += d * d;
      bias += d;
    }
    rms = std::sqrt(rms / result.mesh.vertices.size());
    bias /= result.mesh.vertices.size();
    relief_range = result.height.maxCoeff() - result.height.minCoeff();
    // The mesh faces the camera (world +z here).
    int facing = 0;
    for (const Eigen::Vector3i& t : result.mesh.triangles) {
      const auto& m = result.mesh.vertices;
      facing += (m[t[1]] - m[t[0]]).cross(m[t[2]] - m[t[0]]).z() > 0;
    }
    std::printf(
        "%s: slope RMS error %.4f (largest true slope %.2f), gain %.4f; height RMS error %.4f, "
        "mean %.4f scene units of a %.2f relief\n",
        type == DetectorType::k4Q ? "4Q" : "3Q", e.rms, e.max_true, result.gain, rms, bias,
        relief_range);
    EXPECT_EQ(facing, static_cast<int>(result.mesh.triangles.size()));
    // What is left, for 4Q and 3Q alike, is 8-bit quantisation and the linearisation's slight
    // compression of the slopes; the heights inherit it, a small fraction of the relief, with
    // next to no mean offset.
    EXPECT_LT(e.rms, 0.01);
    EXPECT_LT(rms, 0.03);
    EXPECT_LT(std::abs(bias), 0.01);
  }
}

// The simulator's Φ̄ has segment gains that differ by up to ±5 % (as real segments do) and a
// tilt polynomial; photometric stereo does not know them, and the gain differences become a
// nearly constant slope bias of the order of (relative gain difference)/k.
TEST(PhotometricStereo, UnknownSegmentGainsBiasTheSlopesALittle) {
  const Relief relief;
  for (DetectorType type : {DetectorType::k4Q, DetectorType::k3Q}) {
    const std::vector<double> azimuths = DefaultSegmentAzimuthsDeg(type);
    DetectorGeometry detector;
    detector.segment_azimuths_deg = azimuths;
    const View view = RenderRelief(relief, azimuths, SimulatedBseParameters(detector, {}));
    std::vector<FloatImage> segments;
    for (const ByteImage& b : view.segments) segments.push_back(PrepareBseImage(b));
    const BseLinearisation lin =
        LineariseBseResponse(BseForwardModel(azimuths), NominalBseParameters(azimuths));
    const SlopeErrors e = CompareSlopes(EstimateSlopes(segments, lin, {}), relief);
    std::printf("%s with the simulator's segment gains: slope RMS error %.4f\n",
                type == DetectorType::k4Q ? "4Q" : "3Q", e.rms);
    // A wider bound for 3Q: three segments average their gain errors less, and their k is
    // smaller.
    EXPECT_LT(e.rms, type == DetectorType::k4Q ? 0.06 : 0.12);
  }
}

TEST(PhotometricStereo, DropsPixelsWithoutSignalOrDepthAndChecksTheView) {
  const Relief relief;
  const std::vector<double> azimuths = DefaultSegmentAzimuthsDeg(DetectorType::k4Q);
  View view = RenderRelief(relief, azimuths, NominalBseParameters(azimuths));
  for (ByteImage& s : view.segments) s.block(0, 0, 10, 10).setZero();  // no signal
  view.depth.block(30, 40, 5, 5).setConstant(std::nanf(""));           // no depth
  Dataset dataset;
  dataset.manifest.segment_azimuths_deg = azimuths;
  dataset.views.push_back(view);
  dataset.views.push_back(view);
  dataset.views[1].index = 2;
  dataset.views[1].segments.clear();  // depth-only
  const PhotometricStereoResult result = PhotometricStereo(dataset, {});
  EXPECT_EQ(result.view, 1);  // the only view with BSE
  // The blur brightens the dark square's rim: 9 × 9 pixels are left without signal.
  EXPECT_EQ(result.signal_pixels, kWidth * kHeight - 9 * 9);
  EXPECT_EQ(result.mesh_pixels, kWidth * kHeight - 9 * 9 - 25);
  EXPECT_TRUE(std::isnan(result.height(0, 0)));
  EXPECT_TRUE(std::isnan(result.height(32, 42)));
  EXPECT_FALSE(std::isnan(result.height(50, 50)));

  PhotometricStereoOptions options;
  options.view = 3;
  try {
    PhotometricStereo(dataset, options);
    ADD_FAILURE() << "view 3 of 2 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("photometric.view"), std::string::npos) << e.what();
  }
  options.view = 2;
  EXPECT_THROW(PhotometricStereo(dataset, options), InputError);  // depth-only
  options.view = 0;
  options.min_signal = 2;
  EXPECT_THROW(PhotometricStereo(dataset, options), InputError);
}

TEST(PhotometricStereo, TopViewIsTheUntiltedViewOfTheStagePlan) {
  Dataset dataset;
  for (const StagePose& pose : PlanStagePoses({})) {
    const Camera camera(Projection::kOrthographic, OrthographicIntrinsics(1.0, 4, 4), pose.R,
                        pose.t, 4, 4);
    dataset.views.push_back({pose.view,
                             camera,
                             FloatImage::Zero(4, 4),
                             FloatImage::Zero(4, 4),
                             {ByteImage::Zero(4, 4)},
                             {}});
  }
  EXPECT_EQ(TopView(dataset), 10);
}

}  // namespace
}  // namespace semfield
