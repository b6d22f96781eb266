#pragma once
// Image files (PNG through OpenCV) and the BSE preprocessing of SPEC §2.
#include <filesystem>

#include "semfield/core/image.h"

namespace semfield {

// An 8-bit grey image. A colour PNG of grey pixels (some microscopes save those) is
// converted; 16-bit and unreadable files are an InputError naming the file.
ByteImage ReadGreyImage(const std::filesystem::path& path);

// Written atomically. The format follows the extension (.png recommended).
void WriteGreyImage(const std::filesystem::path& path, const ByteImage& image);

// RGB pictures for people to look at (row-major, 3 bytes per pixel, R G B).
void WriteRgbImage(const std::filesystem::path& path, int width, int height,
                   const std::vector<std::uint8_t>& rgb);

// SPEC §2: grey → 3×3 Gaussian blur (σ = 1 px, borders reflected) → scaled to [0, 1].
FloatImage PrepareBseImage(const ByteImage& image);

// Float image in [0, 1] (values outside are clamped, NaN → 0) to 8 bits, rounding.
ByteImage ToByteImage(const FloatImage& image);

}  // namespace semfield
