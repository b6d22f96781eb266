#pragma once
// Image files (PNG through OpenCV) and the BSE preprocessing of SPEC §2.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "semfield/core/image.h"

namespace semfield {

// An 8-bit grey PNG. A colour or palette PNG of grey, opaque pixels (some microscopes save
// those) is its grey; a colour image, transparency, 16-bit samples, another format under the
// name (a JPEG named .png), a size beyond kMostImageSide or memory, and unreadable files are
// an InputError naming the file.
ByteImage ReadGreyImage(const std::filesystem::path& path);
// The same from the file's bytes; `what` names it in messages.
ByteImage DecodeGreyImage(std::span<const std::byte> bytes, const std::string& what);
inline constexpr std::uint32_t kMostImageSide = 65536;
// (width, height) of a PNG, from its header alone.
std::pair<int, int> ReadPngSize(const std::filesystem::path& path);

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
