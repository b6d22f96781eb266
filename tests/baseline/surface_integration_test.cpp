#include "semfield/baseline/surface_integration.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include <gtest/gtest.h>

#include "semfield/baseline/frankot_chellappa.h"
#include "semfield/core/error.h"

namespace semfield {
namespace {

constexpr int kW = 80, kH = 60;

// A height that is not periodic (a tilt and a bump against the border): h(r, c) in pixels.
double Height(double r, double c) {
  return 0.05 * c - 0.03 * r + 6 * std::exp(-((c - 70) * (c - 70) + (r - 20) * (r - 20)) / 80.0);
}

struct Slopes {
  FloatImage dcol{kH, kW}, drow{kH, kW};
};

// Central differences of h at the pixel centres: exact for the tilt, and for the bump to the
// step's second order.
Slopes SlopesOf() {
  Slopes s;
  const double e = 1e-4;
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      s.dcol(r, c) = static_cast<float>((Height(r, c + e) - Height(r, c - e)) / (2 * e));
      s.drow(r, c) = static_cast<float>((Height(r + e, c) - Height(r - e, c)) / (2 * e));
    }
  return s;
}

// Error after the free offset: RMS over the pixels that have a height.
double OffsetFreeRms(const FloatImage& h) {
  double mean = 0;
  int n = 0;
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c)
      if (std::isfinite(h(r, c))) mean += h(r, c) - Height(r, c), ++n;
  mean /= n;
  double sum = 0;
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c)
      if (std::isfinite(h(r, c))) sum += std::pow(h(r, c) - Height(r, c) - mean, 2);
  return std::sqrt(sum / n);
}

// Without a slope in a band (no signal there), Fourier integration must take the band as
// flat; least squares leaves it out and integrates around it.
TEST(SlopeIntegration, RecoversANonPeriodicHeightAroundAGapWhereFourierFlattensIt) {
  Slopes s = SlopesOf();
  const IntegratedHeight whole = IntegrateSlopes(s.dcol, s.drow, ByteImage::Ones(kH, kW));
  EXPECT_EQ(whole.regions, 1);
  EXPECT_EQ(whole.pixels, kW * kH);
  EXPECT_EQ(whole.equations, (kW - 1) * kH + kW * (kH - 1));
  EXPECT_NEAR(whole.height.mean(), 0, 1e-4);  // the slopes leave the offset free
  // The mean-of-slopes difference rule is second-order accurate: what is left is the bump's
  // curvature over one pixel.
  EXPECT_LT(OffsetFreeRms(whole.height), 0.01);

  ByteImage kinds = ByteImage::Ones(kH, kW);
  kinds.block(5, 30, 50, 6).setZero();
  s.dcol.block(5, 30, 50, 6).setZero();
  s.drow.block(5, 30, 50, 6).setZero();
  const IntegratedHeight gap = IntegrateSlopes(s.dcol, s.drow, kinds);
  FloatImage fourier = FrankotChellappa(s.dcol, s.drow);
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c)
      if (!kinds(r, c)) fourier(r, c) = std::numeric_limits<float>::quiet_NaN();
  const double least_squares = OffsetFreeRms(gap.height), fourier_error = OffsetFreeRms(fourier);
  std::printf("around a gap: RMS height error least squares %.4f px, Frankot-Chellappa %.4f px\n",
              least_squares, fourier_error);
  EXPECT_EQ(gap.regions, 1);  // connected above and below the band
  EXPECT_LT(least_squares, 0.02);
  EXPECT_LT(least_squares, 0.2 * fourier_error);
}

// Pixels of surface without a slope (kFill) get heights between their neighbours'.
TEST(SlopeIntegration, FillPixelsAreInterpolated) {
  const Slopes s = SlopesOf();
  ByteImage kinds = ByteImage::Ones(kH, kW);
  kinds.block(40, 10, 4, 4).setConstant(kFill);
  const IntegratedHeight h = IntegrateSlopes(s.dcol, s.drow, kinds);
  EXPECT_EQ(h.filled, 16);
  EXPECT_LT(OffsetFreeRms(h.height), 0.02);  // a tilted plane there: nearly harmonic
}

TEST(SlopeIntegration, MaskedPixelsAreHolesAndSeparateRegionsEachHaveZeroMean) {
  const Slopes s = SlopesOf();
  ByteImage mask = ByteImage::Ones(kH, kW);
  mask.block(25, 0, 3, kW).setZero();  // a cut: two regions
  mask.block(5, 10, 6, 6).setZero();   // a hole in the upper one
  mask(50, 50) = 0;
  FloatImage drow = s.drow;
  drow(40, 20) = std::numeric_limits<float>::quiet_NaN();  // a slope that is not finite
  const IntegratedHeight h = IntegrateSlopes(s.dcol, drow, mask);
  EXPECT_EQ(h.regions, 2);
  EXPECT_TRUE(std::isnan(h.height(26, 3)));
  EXPECT_TRUE(std::isnan(h.height(7, 12)));
  EXPECT_TRUE(std::isnan(h.height(50, 50)));
  EXPECT_TRUE(std::isnan(h.height(40, 20)));
  for (const auto& [top, rows] : {std::pair{0, 25}, std::pair{28, kH - 28}}) {
    double mean = 0, truth = 0;
    int n = 0;
    for (int r = top; r < top + rows; ++r)
      for (int c = 0; c < kW; ++c)
        if (std::isfinite(h.height(r, c))) mean += h.height(r, c), truth += Height(r, c), ++n;
    EXPECT_NEAR(mean / n, 0, 1e-3);
    // Within the region the shape is right: the difference to the truth is a constant.
    double spread = 0;
    for (int r = top; r < top + rows; ++r)
      for (int c = 0; c < kW; ++c)
        if (std::isfinite(h.height(r, c)))
          spread =
              std::max(spread, std::abs(h.height(r, c) - mean / n - (Height(r, c) - truth / n)));
    EXPECT_LT(spread, 0.1) << "region from row " << top;
  }
}

// Scattered wrong slopes (noise at grazing incidence) each dent plain least squares around
// them; the Huber weights confine them.
TEST(SlopeIntegration, RobustWeightsConfineScatteredWrongSlopes) {
  Slopes s = SlopesOf();
  for (int k = 0; k < 60; ++k) {
    const int r = (k * 37) % kH, c = (k * 53 + 7) % kW;
    s.dcol(r, c) += 3;
    s.drow(r, c) -= 2;
  }
  SlopeIntegrationOptions plain;
  plain.robust_iterations = 0;
  const ByteImage all = ByteImage::Ones(kH, kW);
  const double plain_error = OffsetFreeRms(IntegrateSlopes(s.dcol, s.drow, all, plain).height);
  const double robust_error = OffsetFreeRms(IntegrateSlopes(s.dcol, s.drow, all).height);
  std::printf("60 wrong slopes: RMS height error %.3f px plain, %.3f px robust\n", plain_error,
              robust_error);
  EXPECT_LT(robust_error, 0.5 * plain_error);
}

TEST(SlopeIntegration, ChecksItsSettingsAndSizes) {
  SlopeIntegrationOptions options;
  options.huber_sigmas = 0;
  EXPECT_THROW(options.Check(), InputError);
  options = {};
  options.robust_iterations = -1;
  EXPECT_THROW(options.Check(), InputError);
  EXPECT_THROW(
      IntegrateSlopes(FloatImage::Zero(3, 3), FloatImage::Zero(3, 4), ByteImage::Ones(3, 3)),
      std::invalid_argument);
  const IntegratedHeight none =
      IntegrateSlopes(FloatImage::Zero(3, 3), FloatImage::Zero(3, 3), ByteImage::Zero(3, 3));
  EXPECT_EQ(none.pixels, 0);
  EXPECT_TRUE(none.height.array().isNaN().all());
}

}  // namespace
}  // namespace semfield
