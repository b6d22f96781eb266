#include "semfield/acquisition/tiff_file.h"

#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

TEST(TiffFile, RoundTripOf8And16BitWithVendorTags) {
  testing::TempDir dir;
  for (const int bits : {8, 16}) {
    TiffImage image;
    image.width = 7;
    image.height = 5;
    image.bits = bits;
    for (int i = 0; i < 35; ++i)
      image.pixels.push_back(static_cast<std::uint16_t>(bits == 8 ? i * 7 : i * 1871));
    image.texts[kZeissTag] = "AP_WD\r\nWD = 8.5 mm\xb0\r\n";
    image.texts[kThermoFisherTag] = "[Beam]\nHV=5000\n";
    const auto path = dir / ("image" + std::to_string(bits) + ".tif");
    WriteTiff(path, image);
    const TiffImage back = ReadTiff(path);
    EXPECT_EQ(back.width, 7);
    EXPECT_EQ(back.height, 5);
    EXPECT_EQ(back.bits, bits);
    EXPECT_EQ(back.pixels, image.pixels);
    EXPECT_EQ(back.texts, image.texts);
  }
  std::ofstream(dir / "not.tif") << "this is not a TIFF";
  try {
    ReadTiff(dir / "not.tif");
    FAIL() << "a text file was read as a TIFF";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not.tif: not a readable TIFF file"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ReadTiff(dir / "missing.tif"), InputError);
}

// Depth maps: 32-bit floats with NaN survive; an integer image is refused by name.
TEST(TiffFile, FloatImagesRoundTrip) {
  testing::TempDir dir;
  FloatImage depth(3, 4);
  for (Eigen::Index i = 0; i < depth.size(); ++i) depth.data()[i] = 0.25f * i - 1e-7f;
  depth(1, 2) = std::numeric_limits<float>::quiet_NaN();
  WriteFloatTiff(dir / "depth.tif", depth);
  const FloatImage back = ReadFloatTiff(dir / "depth.tif");
  ASSERT_EQ(back.rows(), 3);
  ASSERT_EQ(back.cols(), 4);
  for (Eigen::Index i = 0; i < depth.size(); ++i)
    if (i != 6) EXPECT_EQ(back.data()[i], depth.data()[i]);
  EXPECT_TRUE(std::isnan(back(1, 2)));
  TiffImage grey;
  grey.width = grey.height = 2;
  grey.bits = 16;
  grey.pixels = {1, 2, 3, 4};
  WriteTiff(dir / "grey.tif", grey);
  try {
    ReadFloatTiff(dir / "grey.tif");
    FAIL() << "a 16-bit image was read as floats";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grey.tif: expected one 32-bit float sample"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace semfield
