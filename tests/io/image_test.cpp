#include "semfield/io/image_file.h"

#include <cmath>
#include <span>
#include <string>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "support/memory_limit.h"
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

std::string ErrorOf(const std::filesystem::path& path) {
  try {
    ReadGreyImage(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(read without error)";
}

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A BSE image is a detector signal: colour, a lossy format under a .png name, or a size no
// detector writes are refused, naming the file (they used to be read as grey).
TEST(Image, ColourJpegAndImplausibleSizesAreRefused) {
  testing::TempDir dir;
  WriteRgbImage(dir / "colour.png", 2, 1, {10, 10, 10, 200, 180, 200});
  EXPECT_TRUE(Has(ErrorOf(dir / "colour.png"), "colour.png: is a colour image (pixel 1,0"))
      << ErrorOf(dir / "colour.png");
  WriteGreyImage(dir / "lossy.jpg", ByteImage::Constant(8, 8, 100));
  std::filesystem::rename(dir / "lossy.jpg", dir / "lossy.png");
  EXPECT_TRUE(Has(ErrorOf(dir / "lossy.png"), "lossy.png: is a JPEG file, expected a PNG"))
      << ErrorOf(dir / "lossy.png");
  WriteFileAtomically(dir / "text.png", std::as_bytes(std::span("not an image", 12)));
  EXPECT_TRUE(Has(ErrorOf(dir / "text.png"), "text.png: is not a PNG file"))
      << ErrorOf(dir / "text.png");

  // A valid grey PNG whose header is edited to declare a larger image: refused from the
  // header, before any pixel is inflated.
  WriteGreyImage(dir / "small.png", ByteImage::Constant(8, 8, 7));
  std::vector<std::byte> png = ReadFileBytes(dir / "small.png");
  auto declare = [&](std::uint32_t width, std::uint32_t height, const char* name) {
    for (int i = 0; i < 4; ++i) {
      png[16 + i] = static_cast<std::byte>(width >> (24 - 8 * i));
      png[20 + i] = static_cast<std::byte>(height >> (24 - 8 * i));
    }
    WriteFileAtomically(dir / name, png);
  };
  declare(70000, 8, "wide.png");
  EXPECT_TRUE(Has(ErrorOf(dir / "wide.png"), "declares 70000x8 pixels; at most 65536"))
      << ErrorOf(dir / "wide.png");
  declare(60000, 60000, "huge.png");
  testing::MemoryLimit limit("1G");
  EXPECT_TRUE(Has(ErrorOf(dir / "huge.png"), "does not fit in the memory available"))
      << ErrorOf(dir / "huge.png");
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
