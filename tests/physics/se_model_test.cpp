#include "semfield/physics/se_model.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "semfield/core/error.h"

namespace semfield {
namespace {

struct Maps {
  FloatImage nx, ny, nz, z, albedo;
  SeInputs Inputs(double pixel) const { return {&nx, &ny, &nz, &z, &albedo, pixel}; }
};

Maps Uniform(int size, const Eigen::Vector3d& m) {
  Maps maps{FloatImage::Constant(size, size, static_cast<float>(m.x())),
            FloatImage::Constant(size, size, static_cast<float>(m.y())),
            FloatImage::Constant(size, size, static_cast<float>(m.z())),
            FloatImage::Constant(size, size, 10.0f), FloatImage::Ones(size, size)};
  return maps;
}

TEST(SeModel, TiltContrastFollowsInverseCosine) {
  SeOptions options;
  options.side_gain = 0;
  for (double theta_deg : {0.0, 30.0, 60.0, 80.0}) {
    const double theta = theta_deg * std::numbers::pi / 180.0;
    Maps maps = Uniform(9, {std::sin(theta), 0, std::cos(theta)});
    // A plane: its z-depth grows along x as its slope says (a steep face, not a step).
    for (int c = 0; c < 9; ++c)
      maps.z.col(c).setConstant(static_cast<float>(10 + 0.1 * c * std::tan(theta)));
    const FloatImage signal = RenderSeSignal(options, maps.Inputs(0.1));
    const double clamped = std::min(theta_deg, options.max_tilt_deg) * std::numbers::pi / 180.0;
    EXPECT_NEAR(signal(4, 4), options.gain / std::cos(clamped), 1e-5) << theta_deg;
  }
}

TEST(SeModel, ConvexEdgesAndStepRimsAreBrighter) {
  SeOptions options;
  options.side_gain = 0;
  // A cylinder ridge along image y: normals turn from −x to +x across the columns (convex).
  const int size = 41;
  Maps maps = Uniform(size, {0, 0, 1});
  for (int c = 0; c < size; ++c) {
    const double a = (c - 20) * 0.04;
    maps.nx.col(c).setConstant(static_cast<float>(std::sin(a)));
    maps.nz.col(c).setConstant(static_cast<float>(std::cos(a)));
  }
  const FloatImage ridge = RenderSeSignal(options, maps.Inputs(0.1));
  EXPECT_GT(ridge(20, 20), options.gain * 1.05);
  // The concave version is not brightened by the edge term.
  maps.nx *= -1.0f;
  const FloatImage valley = RenderSeSignal(options, maps.Inputs(0.1));
  EXPECT_NEAR(valley(20, 20), options.gain / std::cos(0.0), 1e-5);

  // A step: the left half is 2 µm higher (smaller z-depth) than the right half.
  Maps step = Uniform(size, {0, 0, 1});
  step.z.leftCols(20).setConstant(8.0f);
  const FloatImage s = RenderSeSignal(options, step.Inputs(0.1));
  EXPECT_GT(s(20, 19), options.gain + 0.1 * options.edge_gain);
  EXPECT_NEAR(s(20, 2), options.gain, 1e-4);
}

TEST(SeModel, AlbedoIsFixedToTheSurfaceAndBounded) {
  const SeOptions options;
  double lo = 2, hi = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p(0.013 * i, 0.007 * i, -0.011 * i);
    const double a = SeAlbedo(options, p, 42);
    EXPECT_EQ(a, SeAlbedo(options, p, 42));
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  EXPECT_GE(lo, 1 - options.texture_amplitude);
  EXPECT_LE(hi, 1 + options.texture_amplitude);
  EXPECT_GT(hi - lo, options.texture_amplitude);  // it does vary
}

TEST(SeModel, BadSettingsAreReported) {
  SeOptions options;
  options.max_tilt_deg = 90;
  EXPECT_THROW(options.Check(), InputError);
  options = {};
  options.texture_wavelength_um = 0;
  EXPECT_THROW(options.Check(), InputError);
}

}  // namespace
}  // namespace semfield
