#include "semfield/baseline/frankot_chellappa.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

namespace semfield {
namespace {

// A smooth height that is not periodic: a Gaussian bump off-centre plus a tilt, in pixels.
struct Bump {
  double amplitude = 6, sigma = 9, col0 = 30, row0 = 22, tilt_col = 0.15, tilt_row = -0.08;
  double Height(double c, double r) const {
    return amplitude * std::exp(-((c - col0) * (c - col0) + (r - row0) * (r - row0)) /
                                (2 * sigma * sigma)) +
           tilt_col * c + tilt_row * r;
  }
  double DCol(double c, double r) const {
    return -(c - col0) / (sigma * sigma) * (Height(c, r) - tilt_col * c - tilt_row * r) + tilt_col;
  }
  double DRow(double c, double r) const {
    return -(r - row0) / (sigma * sigma) * (Height(c, r) - tilt_col * c - tilt_row * r) + tilt_row;
  }
};

double RmsAfterMean(const FloatImage& a, const FloatImage& b) {
  const double mean = (a - b).cast<double>().mean();
  return std::sqrt(((a - b).cast<double>().array() - mean).square().mean());
}

TEST(FrankotChellappa, IntegratesTheAnalyticGradientOfATiltedBump) {
  const Bump bump;
  const int H = 48, W = 64;
  FloatImage p(H, W), q(H, W), truth(H, W);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      p(r, c) = static_cast<float>(bump.DCol(c, r));
      q(r, c) = static_cast<float>(bump.DRow(c, r));
      truth(r, c) = static_cast<float>(bump.Height(c, r));
    }
  const FloatImage h = FrankotChellappa(p, q);
  ASSERT_EQ(h.rows(), H);
  ASSERT_EQ(h.cols(), W);
  EXPECT_NEAR(h.cast<double>().mean(), 0.0, 1e-6);
  const double rms = RmsAfterMean(h, truth);
  const double range = truth.maxCoeff() - truth.minCoeff();
  std::printf("Frankot-Chellappa: RMS error %.4f px of a %.2f px relief\n", rms, range);
  // Well below the bound: mirrored, the tilt needs no wrap-around.
  EXPECT_LT(rms, 0.015);
}

TEST(FrankotChellappa, IsLinearAndScalesWithTheGradient) {
  const Bump bump;
  FloatImage p(20, 30), q(20, 30);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 30; ++c) {
      p(r, c) = static_cast<float>(bump.DCol(c, r));
      q(r, c) = static_cast<float>(bump.DRow(c, r));
    }
  const FloatImage a = FrankotChellappa(p, q);
  const FloatImage b = FrankotChellappa(FloatImage(2.5f * p), FloatImage(2.5f * q));
  EXPECT_LT((b - 2.5f * a).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_THROW(FrankotChellappa(p, FloatImage::Zero(20, 29)), std::logic_error);
}

}  // namespace
}  // namespace semfield
