#include "semfield/physics/detector.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "semfield/core/error.h"

namespace semfield {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

TEST(DetectorGeometry, DefaultsSpanSixteenToFortyNineDegrees) {
  const DetectorGeometry detector;
  detector.Check();
  EXPECT_NEAR(detector.PolarMinRad() / kDegree, 15.95, 0.01);
  EXPECT_NEAR(detector.PolarMaxRad() / kDegree, 48.81, 0.01);
  EXPECT_NEAR(detector.AzimuthWidthRad() / kDegree, 87.0, 1e-9);
  DetectorGeometry three;
  three.segment_azimuths_deg = {90, 210, 330};
  EXPECT_NEAR(three.AzimuthWidthRad() / kDegree, 117.0, 1e-9);
}

// The closed form of SPEC §9 against a numerical integral of max(m·ω, 0) over the
// directions SegmentDirection produces (uniform in solid angle): checks both.
TEST(DetectorGeometry, LambertianResponseMatchesNumericalIntegral) {
  for (const std::vector<double>& azimuths :
       {std::vector<double>{-65.0, 205.0, 115.0, 25.0}, std::vector<double>{90.0, 210.0, 330.0}}) {
    DetectorGeometry detector;
    detector.segment_azimuths_deg = azimuths;
    const LambertianResponse response = SegmentLambertianResponse(detector);
    const int n = 250;
    for (int segment = 0; segment < detector.SegmentCount(); ++segment) {
      for (double theta_deg : {0.0, 20.0, 35.0}) {
        for (double dphi_deg : {0.0, 70.0, 180.0}) {
          const double theta = theta_deg * kDegree;
          const double phi = azimuths[segment] * kDegree + dphi_deg * kDegree;
          const Eigen::Vector3d m(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                  std::cos(theta));
          double sum = 0;
          for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j)
              sum += std::max(
                  m.dot(detector.SegmentDirection(segment, (i + 0.5) / n, (j + 0.5) / n)), 0.0);
          const double integral = sum / (n * n) * detector.SolidAngle();
          const double closed =
              response.D * std::sin(theta) * std::cos(phi - azimuths[segment] * kDegree) +
              response.E * std::cos(theta);
          EXPECT_NEAR(integral, closed, 1e-5 * response.E)
              << "segment " << segment << " θ " << theta_deg << " Δφ " << dphi_deg;
        }
      }
    }
  }
}

TEST(DetectorGeometry, SimulatedParametersAreBrightestFacingTheSegment) {
  const DetectorGeometry detector;
  SimulatedBseOptions options;
  options.p = {0, 0, 0, 0};
  const BseParameters params = SimulatedBseParameters(detector, options);
  const BseForwardModel model(detector.segment_azimuths_deg);
  for (int i = 0; i < 4; ++i) {
    // The maximum over θ of F_i at φ = φ_i reaches ≈ brightest·gain.
    double best = 0;
    for (int t = 0; t <= 900; ++t)
      best = std::max(best, model.Evaluate(params, i, t * 0.1 * kDegree, model.AzimuthRad(i)));
    EXPECT_NEAR(best, params.c[i] + (0.8 - params.c[i]) * options.gains[i], 1e-6);
    EXPECT_GT(params.d[i], 0);
    EXPECT_GT(params.e[i], 0);
    EXPECT_NEAR(params.d[i] / params.e[i],
                SegmentLambertianResponse(detector).D / SegmentLambertianResponse(detector).E,
                1e-12);
  }
  // A surface tilted toward segment i's azimuth is brighter in segment i than in any other.
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) {
      if (k == i) continue;
      EXPECT_GT(model.Evaluate(params, i, 30 * kDegree, model.AzimuthRad(i)) - params.c[i],
                model.Evaluate(params, k, 30 * kDegree, model.AzimuthRad(i)) - params.c[k]);
    }
  }
}

TEST(DetectorGeometry, SegmentDirectionsPointAtTheSegment) {
  const DetectorGeometry detector;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d centre = detector.SegmentDirection(i, 0.5, 0.5);
    EXPECT_NEAR(centre.norm(), 1.0, 1e-12);
    EXPECT_GT(centre.z(), 0);  // toward the detector, above the specimen
    EXPECT_NEAR(std::atan2(centre.y(), centre.x()),
                std::remainder(detector.segment_azimuths_deg[i], 360.0) * kDegree, 1e-12);
    EXPECT_NEAR(std::acos(detector.SegmentDirection(i, 0, 0.5).z()), detector.PolarMinRad(), 1e-9);
    EXPECT_NEAR(std::acos(detector.SegmentDirection(i, 1, 0.5).z()), detector.PolarMaxRad(), 1e-9);
  }
}

TEST(DetectorGeometry, BadSettingsAreReported) {
  DetectorGeometry detector;
  detector.outer_radius_mm = 1.0;
  EXPECT_THROW(detector.Check(), InputError);
  detector = {};
  detector.working_distance_mm = 1.0;
  EXPECT_THROW(detector.Check(), InputError);
  detector = {};
  detector.gap_deg = 95;
  EXPECT_THROW(detector.Check(), InputError);
  detector = {};
  detector.segment_azimuths_deg.clear();
  EXPECT_THROW(detector.Check(), InputError);
}

}  // namespace
}  // namespace semfield
