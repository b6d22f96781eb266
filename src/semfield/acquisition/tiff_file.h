#pragma once
// TIFF files as microscopes write them (libtiff): directory 0 of a grey image of 8 or 16
// bits, with the vendor's metadata in private text tags (ZEISS 34118, Thermo Fisher 34682,
// TESCAN 50431). Written atomically, uncompressed, for the simulator's vendor files.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "semfield/core/image.h"

namespace semfield {

inline constexpr int kZeissTag = 34118;
inline constexpr int kThermoFisherTag = 34682;
inline constexpr int kTescanTag = 50431;

struct TiffImage {
  int width = 0, height = 0;
  int bits = 8;                       // 8 or 16 per sample
  std::vector<std::uint16_t> pixels;  // row-major grey, height × width
  std::map<int, std::string> texts;   // private text tags of directory 0, by tag number

  std::uint16_t at(int row, int col) const {
    return pixels[static_cast<std::size_t>(row) * width + col];
  }
};

// InputError naming the file: not a TIFF, truncated, tiled, more than one sample per pixel
// (unless all samples are equal), or another bit depth.
TiffImage ReadTiff(const std::filesystem::path& path);
void WriteTiff(const std::filesystem::path& path, const TiffImage& image);

// A grey image of 32-bit floats (IEEE), as photogrammetry programs export depth maps.
// InputError naming the file for anything else.
FloatImage ReadFloatTiff(const std::filesystem::path& path);
// The pixel size XResolution and ResolutionUnit give (centimetre or inch), in µm; nullopt
// when the file has none or no unit. InputError naming the file if it is not a TIFF.
std::optional<double> ReadTiffPixelSizeUm(const std::filesystem::path& path);
// `pixel_um` (> 0) goes into XResolution/YResolution as pixels per centimetre, `description`
// (if any) into ImageDescription.
void WriteFloatTiff(const std::filesystem::path& path, const FloatImage& image, double pixel_um = 0,
                    const std::string& description = "");

}  // namespace semfield
