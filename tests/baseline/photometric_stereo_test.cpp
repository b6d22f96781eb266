#include "semfield/baseline/photometric_stereo.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>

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

std::vector<FloatImage> Prepared(const View& view) {
  std::vector<FloatImage> segments;
  for (const ByteImage& b : view.segments) segments.push_back(PrepareBseImage(b));
  return segments;
}

Dataset OneViewDataset(const View& view, DetectorType type, const std::vector<double>& azimuths,
                       AzimuthSource source = AzimuthSource::kGiven) {
  Dataset dataset;
  dataset.manifest.projection = Projection::kOrthographic;
  dataset.manifest.detector = type;
  dataset.manifest.segment_azimuths_deg = azimuths;
  dataset.manifest.segment_azimuths_source = source;
  dataset.views.push_back(view);
  return dataset;
}

// The §6 model is linear in the normal: Φ's own response gives back the normal exactly (up to
// 8-bit quantisation), whatever the gains and offsets, which it knows.
TEST(SegmentResponse, OfKnownParametersRecoversTheSlopes4QAnd3Q) {
  const Relief relief;
  for (DetectorType type : {DetectorType::k4Q, DetectorType::k3Q}) {
    const std::vector<double> azimuths = DefaultSegmentAzimuthsDeg(type);
    DetectorGeometry detector;
    detector.segment_azimuths_deg = azimuths;
    BseParameters params = SimulatedBseParameters(detector, {});
    params.p = {0, 0, 0, 0};  // g ≡ 1: the response is exact
    const View view = RenderRelief(relief, azimuths, params);
    const SlopeErrors e =
        CompareSlopes(EstimateSlopes(Prepared(view), ResponseOf(params, azimuths), {}), relief);
    std::printf("%s, Φ known: slope RMS error %.4f (largest true slope %.2f)\n",
                type == DetectorType::k4Q ? "4Q" : "3Q", e.rms, e.max_true);
    EXPECT_LT(e.rms, 0.01);
  }
  // Two opposite segments cannot give a normal.
  const std::vector<double> opposite{0.0, 180.0};
  EXPECT_THROW(ResponseOf(NominalBseParameters(opposite), opposite), InputError);
}

TEST(PhotometricStereo, RecoversSlopesAndHeightOfARenderedRelief4QAnd3Q) {
  const Relief relief;
  for (DetectorType type : {DetectorType::k4Q, DetectorType::k3Q}) {
    const std::vector<double> azimuths = DefaultSegmentAzimuthsDeg(type);
    const BseParameters params = NominalBseParameters(azimuths);
    const View view = RenderRelief(relief, azimuths, params);
    // The detector known (a calibration): the tilt of the relief stays a tilt.
    PhotometricStereoOptions options;
    options.calibration = DetectorCalibration{params, azimuths, "test"};
    const PhotometricStereoResult result =
        PhotometricStereo(OneViewDataset(view, type, azimuths), options);
    EXPECT_EQ(result.view, 1);
    EXPECT_EQ(result.azimuth_source, "calibration");
    EXPECT_EQ(result.mesh_pixels, kWidth * kHeight);
    EXPECT_EQ(result.mesh.triangles.size(), 2u * (kWidth - 1) * (kHeight - 1));
    // Heights: the mesh's vertices against the relief, anchored by the exact depth.
    double rms = 0, bias = 0;
    for (const Eigen::Vector3d& v : result.mesh.vertices) {
      const double d = v.z() - relief.Height(v.x(), v.y());
      rms += d * d;
      bias += d;
    }
    rms = std::sqrt(rms / result.mesh.vertices.size());
    bias /= result.mesh.vertices.size();
    const double relief_range = result.height.maxCoeff() - result.height.minCoeff();
    // The mesh faces the camera (world +z here).
    int facing = 0;
    for (const Eigen::Vector3i& t : result.mesh.triangles) {
      const auto& m = result.mesh.vertices;
      facing += (m[t[1]] - m[t[0]]).cross(m[t[2]] - m[t[0]]).z() > 0;
    }
    std::printf(
        "%s: height RMS error %.4f, mean %.4f scene units of a %.2f relief; %lld equations, "
        "misfit %.4f\n",
        type == DetectorType::k4Q ? "4Q" : "3Q", rms, bias, relief_range,
        static_cast<long long>(result.integration.equations), result.integration.rms_misfit);
    EXPECT_EQ(facing, static_cast<int>(result.mesh.triangles.size()));
    EXPECT_EQ(result.integration.regions, 1);
    // What is left is 8-bit quantisation, with next to no mean offset.
    EXPECT_LT(rms, 0.03);
    EXPECT_LT(std::abs(bias), 0.01);
  }
}

// The simulator's Φ̄ has segment gains that differ by up to ±5 % (as real segments do) and a
// tilt polynomial. Equalised on a surface of zero mean slope, the gains leave a slope error
// well below what they cause unequalised (of the order of the gain difference over
// d/(c + e)).
TEST(PhotometricStereo, UnknownSegmentGainsAreEqualisedOnAZeroMeanSlope) {
  Relief relief;
  relief.tilt_x = relief.tilt_y = 0;  // a level border: the bump well inside the field
  relief.sigma = 3;
  for (DetectorType type : {DetectorType::k4Q, DetectorType::k3Q}) {
    const std::vector<double> azimuths = DefaultSegmentAzimuthsDeg(type);
    DetectorGeometry detector;
    detector.segment_azimuths_deg = azimuths;
    const View view = RenderRelief(relief, azimuths, SimulatedBseParameters(detector, {}));
    const std::vector<FloatImage> segments = Prepared(view);
    const ByteImage all = ByteImage::Ones(kHeight, kWidth);
    const ResponseCalibration calibration = SelfCalibrate(segments, all, azimuths);
    SegmentResponse unequalised = calibration.response;
    for (double& g : unequalised.gains) g = 1;
    const SlopeErrors equalised =
        CompareSlopes(EstimateSlopes(segments, calibration.response, {}), relief);
    const SlopeErrors plain = CompareSlopes(EstimateSlopes(segments, unequalised, {}), relief);
    std::printf(
        "%s with the simulator's gains: slope RMS error %.4f equalised, %.4f not; gains %s\n",
        type == DetectorType::k4Q ? "4Q" : "3Q", equalised.rms, plain.rms,
        fmt::format("{:.3f}", fmt::join(calibration.response.gains, ", ")).c_str());
    EXPECT_LT(equalised.rms, 0.02);
    EXPECT_LT(equalised.rms, 0.5 * plain.rms);
    // The gains found are the simulator's relative ones, within what its unequal dark offsets
    // (0.09 … 0.11) add to a segment's flat reading.
    const std::vector<double> truth{1.00, 0.95, 1.05, 0.97};
    double mean = 0;
    for (int i = 0; i < static_cast<int>(azimuths.size()); ++i) mean += truth[i] / azimuths.size();
    for (int i = 0; i < static_cast<int>(azimuths.size()); ++i)
      EXPECT_NEAR(calibration.response.gains[i], truth[i] / mean, 0.02) << "segment " << i + 1;
  }
}

// A layout turned by δ turns every slope by δ; only the true one leaves the field integrable.
// Both handednesses, 4Q and 3Q, a pit as well as a bump; δ + 180° (the relief inverted) is
// told apart by the nominal layout alone.
TEST(PhotometricStereo, EstimatesTheSegmentLayoutFromOneView) {
  for (const double amplitude : {3.0, -3.0}) {
    Relief relief;
    relief.amplitude = amplitude;
    for (DetectorType type : {DetectorType::k4Q, DetectorType::k3Q}) {
      const int K = SegmentCount(type);
      for (const int handedness : {1, -1}) {
        // The true layout: 17° from the nominal one, which is the SPEC §1 default's offset
        // with either handedness.
        const std::vector<double> nominal = DefaultSegmentAzimuthsDeg(type);
        LayoutEstimate truth;
        truth.offset_deg = nominal[0] + 17;
        truth.handedness = handedness;
        const std::vector<double> azimuths = truth.AzimuthsDeg(K);
        const View view = RenderRelief(relief, azimuths, NominalBseParameters(azimuths));
        const PhotometricStereoResult result =
            PhotometricStereo(OneViewDataset(view, type, nominal, AzimuthSource::kDefault), {});
        SCOPED_TRACE(fmt::format("{} {}, amplitude {}", ToString(type),
                                 handedness > 0 ? "counter-clockwise" : "clockwise", amplitude));
        ASSERT_TRUE(result.layout.has_value());
        std::printf("%s %s, amplitude %+.0f: offset %.2f° (true %.2f°), curl ratio %.3f vs %.3f\n",
                    std::string(ToString(type)).c_str(), handedness > 0 ? "ccw" : "cw", amplitude,
                    result.layout->offset_deg, truth.offset_deg, result.layout->curl_ratio,
                    result.layout->other_handedness_curl_ratio);
        EXPECT_TRUE(result.layout->determined);
        EXPECT_EQ(result.azimuth_source, "estimated");
        EXPECT_EQ(result.layout->handedness, handedness);
        for (int i = 0; i < K; ++i) {
          const double error = std::remainder(result.azimuths_deg[i] - azimuths[i], 360.0);
          EXPECT_LT(std::abs(error), 1.0) << "segment " << i + 1;
        }
        // A bump stays a bump, a pit a pit: the centre lies on the relief's side.
        const double centre = result.height(kHeight / 2 + 6, kWidth / 2 + 8);
        EXPECT_GT(centre * amplitude, 0);
      }
    }
  }
}

// A shadowed segment (four segments: one equation to spare) makes the pixel's values fit no
// normal; the pixel is left out and the integration bridges it.
TEST(PhotometricStereo, PixelsWithAShadowedSegmentAreLeftOut) {
  const Relief relief;
  const std::vector<double> azimuths = DefaultSegmentAzimuthsDeg(DetectorType::k4Q);
  View view = RenderRelief(relief, azimuths, NominalBseParameters(azimuths));
  view.segments[2].block(20, 30, 8, 8) /= 3;  // Q3 in shadow there
  const PhotometricStereoResult result =
      PhotometricStereo(OneViewDataset(view, DetectorType::k4Q, azimuths), {});
  EXPECT_GE(result.shadowed_pixels, 6 * 6);
  EXPECT_LE(result.shadowed_pixels, 10 * 10);
  EXPECT_FALSE(std::isnan(result.height(24, 34)));  // bridged
  EXPECT_EQ(result.integration.regions, 1);
}

TEST(PhotometricStereo, DropsPixelsWithoutSignalMeshesThoseWithoutDepthAndChecksTheView) {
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
  // Pixels without coarse depth do not anchor the height, but have one: they are meshed.
  EXPECT_EQ(result.mesh_pixels, kWidth * kHeight - 9 * 9);
  EXPECT_TRUE(std::isnan(result.height(0, 0)));
  EXPECT_FALSE(std::isnan(result.height(32, 42)));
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
