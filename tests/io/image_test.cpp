#include "semfield/io/image_file.h"

#include <cmath>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

TEST(Image, GreyPngRoundTrip) {
  testing::TempDir dir;
  ByteImage image(7, 9);
  for (Eigen::Index i = 0; i < image.size(); ++i)
    image.data()[i] = static_cast<std::uint8_t>(i * 37);
  WriteGreyImage(dir / "a.png", image);
  EXPECT_EQ(ReadGreyImage(dir / "a.png"), image);
  EXPECT_THROW(ReadGreyImage(dir / "missing.png"), InputError);
}

TEST(Image, ColourPngOfGreyPixelsIsConverted) {
  testing::TempDir dir;
  WriteRgbImage(dir / "rgb.png", 2, 1, {10, 10, 10, 200, 200, 200});
  const ByteImage grey = ReadGreyImage(dir / "rgb.png");
  EXPECT_EQ(grey(0, 0), 10);
  EXPECT_EQ(grey(0, 1), 200);
}

TEST(Image, BsePreparationIsAUnitGaussianBlurScaledToOne) {
  ByteImage image = ByteImage::Zero(5, 5);
  image(2, 2) = 255;
  const FloatImage out = PrepareBseImage(image);
  // 3-tap Gaussian, σ = 1: weights e^{-1/2}/(1 + 2e^{-1/2}) and 1/(1 + 2e^{-1/2}).
  const double side = std::exp(-0.5) / (1 + 2 * std::exp(-0.5));
  const double centre = 1 / (1 + 2 * std::exp(-0.5));
  EXPECT_NEAR(out(2, 2), centre * centre, 1e-6);
  EXPECT_NEAR(out(1, 2), side * centre, 1e-6);
  EXPECT_NEAR(out(1, 1), side * side, 1e-6);
  EXPECT_NEAR(out(0, 0), 0, 1e-7);
  EXPECT_NEAR(out.sum(), 1.0, 1e-5);  // energy kept
  const FloatImage flat = PrepareBseImage(ByteImage::Constant(4, 6, 51));
  EXPECT_NEAR(flat.minCoeff(), 0.2, 1e-6);
  EXPECT_NEAR(flat.maxCoeff(), 0.2, 1e-6);
}

TEST(Image, ToByteImageClampsAndRounds) {
  FloatImage f(1, 4);
  f << -0.5f, 0.5f, 2.0f, std::nanf("");
  const ByteImage b = ToByteImage(f);
  EXPECT_EQ(b(0, 0), 0);
  EXPECT_EQ(b(0, 1), 128);
  EXPECT_EQ(b(0, 2), 255);
  EXPECT_EQ(b(0, 3), 0);
}

}  // namespace
}  // namespace semfield
