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

// A strip offset past the end of the file is said in bytes (libtiff's own message printed a
// count of −1 bytes as 18446744069414591748).
TEST(TiffFile, AStripPastTheEndOfTheFileIsSaidPlainly) {
  testing::TempDir dir;
  TiffImage image;
  image.width = 7;
  image.height = 5;
  image.pixels.assign(35, 100);
  WriteTiff(dir / "image.tif", image);
  std::string bytes = testing::Slurp(dir / "image.tif");
  ASSERT_EQ(bytes.substr(0, 2), "II");  // libtiff writes the machine's order
  auto u16 = [&](std::size_t at) {
    return static_cast<unsigned>(static_cast<unsigned char>(bytes[at])) |
           static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 1])) << 8;
  };
  const std::size_t ifd = u16(4) | u16(6) << 16;
  bool patched = false;
  for (unsigned e = 0; e < u16(ifd); ++e) {
    const std::size_t entry = ifd + 2 + 12 * e;
    if (u16(entry) != 273 || (u16(entry + 4) | u16(entry + 6) << 16) != 1) continue;  // one strip
    bytes.replace(entry + 8, 4, std::string("\x00\xff\xff\xff", 4));
    patched = true;
  }
  ASSERT_TRUE(patched);
  std::ofstream(dir / "image.tif", std::ios::binary) << bytes;
  try {
    ReadTiff(dir / "image.tif");
    FAIL() << "read";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("strip 0 lies at bytes 4294967040"), std::string::npos) << message;
    EXPECT_NE(message.find("past the end of the file"), std::string::npos) << message;
    EXPECT_EQ(message.find("18446744"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace semfield
