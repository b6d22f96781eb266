#include "semfield/coarse/segment_azimuths.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "semfield/core/error.h"

namespace semfield {
namespace {

constexpr double kRad = std::numbers::pi / 180;

double AngleBetween(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

// Samples of the full SPEC §6 model (with g(θ) ≠ 1) over normals up to 55° incidence, with
// noise and 15% shadowed pixels (dark), for these azimuths.
AzimuthSamples Synthetic(const std::vector<double>& azimuths_deg, std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.02);
  AzimuthSamples s;
  s.values.resize(azimuths_deg.size());
  for (int i = 0; i < 20000; ++i) {
    const double theta = 55 * kRad * std::sqrt(u(random)), phi = 2 * std::numbers::pi * u(random);
    s.normals.emplace_back(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                           std::cos(theta));
    const double g = 1 + 0.2 * theta - 0.1 * theta * theta;
    for (std::size_t q = 0; q < azimuths_deg.size(); ++q) {
      double v = 0.3 * g * std::sin(theta) * std::cos(phi - azimuths_deg[q] * kRad) +
                 0.2 * g * std::cos(theta) + 0.3 + noise(random);
      if (u(random) < 0.15) v = 0.05 + 0.02 * u(random);  // shadowed from this segment
      s.values[q].push_back(static_cast<float>(v));
    }
  }
  return s;
}

TEST(SegmentAzimuths, RecoveredForUsualAndUnusualLayouts) {
  const std::vector<std::vector<double>> layouts = {
      {-65, 205, 115, 25}, {90, 210, 330}, {10, 100, 190, 280}, {0, 170, 95, 260}};
  for (const auto& truth : layouts) {
    const AzimuthEstimate e = FitSegmentAzimuths(Synthetic(truth, 11));
    ASSERT_EQ(e.segments.size(), truth.size());
    for (std::size_t q = 0; q < truth.size(); ++q) {
      EXPECT_LT(AngleBetween(e.segments[q].azimuth_deg, truth[q]), 1.0) << "Q" << q + 1;
      EXPECT_GT(e.segments[q].sigma_deg, 0);
      EXPECT_LT(e.segments[q].sigma_deg, 1.0);
    }
  }
  // The defaults are regular layouts: 4Q clockwise from −65°, 3Q counter-clockwise from 90°.
  const AzimuthEstimate four = FitSegmentAzimuths(Synthetic(layouts[0], 5));
  EXPECT_EQ(four.layout_handedness, -1);
  EXPECT_LT(AngleBetween(four.layout_offset_deg, -65), 1.0);
  EXPECT_LT(four.layout_max_deviation_deg, 1.0);
  const AzimuthEstimate three = FitSegmentAzimuths(Synthetic(layouts[1], 5));
  EXPECT_EQ(three.layout_handedness, 1);
  EXPECT_LT(AngleBetween(three.layout_offset_deg, 90), 1.0);
  // Regular layouts, the unusual 10°/100°/190°/280° too, are determined; an irregular one is
  // far from any layout and taken for a failed fit.
  for (int i = 0; i < 3; ++i)
    EXPECT_TRUE(FitSegmentAzimuths(Synthetic(layouts[i], 5)).Determined());
  const AzimuthEstimate irregular = FitSegmentAzimuths(Synthetic(layouts[3], 5));
  EXPECT_GT(irregular.layout_max_deviation_deg, irregular.LayoutToleranceDeg());
  EXPECT_FALSE(irregular.Determined());
}

// The detector guess is the SPEC §6 Φ the samples were made with, within what g(θ) ≠ 1
// (up to +10% here) and the shadows leave: c = 0.3, d = 0.3, e = 0.2.
TEST(SegmentAzimuths, TheDetectorGuessIsTheModelsParameters) {
  const AzimuthEstimate e = FitSegmentAzimuths(Synthetic({-65, 205, 115, 25}, 7));
  const DetectorGuess guess = e.Guess();
  ASSERT_EQ(guess.c.size(), 4u);
  for (int q = 0; q < 4; ++q) {
    EXPECT_NEAR(guess.c[q], 0.3, 0.03) << "Q" << q + 1;
    EXPECT_NEAR(guess.d[q], 0.3 * 1.05, 0.03) << "Q" << q + 1;
    EXPECT_NEAR(guess.e[q], 0.2 * 1.05, 0.03) << "Q" << q + 1;
  }
}

TEST(SegmentAzimuths, TooFewSamplesOrADeadSegmentAreErrors) {
  AzimuthSamples few = Synthetic({0, 90, 180, 270}, 1);
  few.normals.resize(50);
  for (auto& v : few.values) v.resize(50);
  EXPECT_THROW(FitSegmentAzimuths(few), InputError);
  AzimuthSamples dead = Synthetic({0, 90, 180, 270}, 1);
  for (float& v : dead.values[2]) v = 0.4f;
  try {
    FitSegmentAzimuths(dead);
    FAIL() << "a constant segment gave an azimuth";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("segment Q3 does not depend"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace semfield
