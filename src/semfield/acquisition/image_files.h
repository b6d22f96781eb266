#pragma once
// The image files an acquisition comes in: a microscope's TIFFs (tiff_file.h), and the PNG,
// JPEG and BMP exports many users have instead, which carry no metadata (views.csv gives the
// pixel size and the stage positions). Each is read by what its first bytes say it is, and
// a file whose name says otherwise is refused: a JPEG named .tif is a lossy re-save.
#include <filesystem>
#include <optional>
#include <string_view>

#include "semfield/acquisition/tiff_file.h"
#include "semfield/core/enum_names.h"

namespace semfield {

enum class ImageFormat { kTiff, kPng, kJpeg, kBmp };

template <>
struct EnumNames<ImageFormat> {
  static constexpr std::string_view kWhat = "image format";
  static constexpr EnumName<ImageFormat> kNames[] = {{ImageFormat::kTiff, "tiff"},
                                                     {ImageFormat::kPng, "png"},
                                                     {ImageFormat::kJpeg, "jpeg"},
                                                     {ImageFormat::kBmp, "bmp"}};
};

// The format a file name says (.tif/.tiff, .png, .jpg/.jpeg, .bmp, any case), or nullopt.
std::optional<ImageFormat> FormatOfName(const std::filesystem::path& path);

// Any of them as a TiffImage: 8- or 16-bit grey (a colour file of grey pixels is its grey; a
// JPEG's within ±3 of grey, its compression's error), without text tags for the exports.
// InputError naming the file: another format than its name says, unreadable, real colour.
TiffImage ReadImageFile(const std::filesystem::path& path);

// An 8-bit grey image as an export: PNG, JPEG (quality 95) or BMP.
void WriteExportedImage(const std::filesystem::path& path, ImageFormat format,
                        const TiffImage& image);

}  // namespace semfield
