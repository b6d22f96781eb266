#include "semfield/acquisition/image_files.h"

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "semfield/core/error.h"
#include "semfield/core/memory_budget.h"
#include "semfield/core/text.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/image_file.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

// What the first bytes say the file is.
std::optional<ImageFormat> FormatOfBytes(const std::vector<std::byte>& bytes) {
  auto starts = [&](std::string_view magic) {
    return bytes.size() >= magic.size() &&
           std::memcmp(bytes.data(), magic.data(), magic.size()) == 0;
  };
  if (starts(std::string_view("II*\0", 4)) || starts(std::string_view("MM\0*", 4)))
    return ImageFormat::kTiff;
  if (starts("\x89PNG\r\n\x1a\n")) return ImageFormat::kPng;
  if (starts("\xff\xd8\xff")) return ImageFormat::kJpeg;
  if (starts("BM")) return ImageFormat::kBmp;
  return std::nullopt;
}

std::uint32_t Big16(const std::vector<std::byte>& b, std::size_t at) {
  return (std::to_integer<std::uint32_t>(b[at]) << 8) | std::to_integer<std::uint32_t>(b[at + 1]);
}
std::uint32_t Big32(const std::vector<std::byte>& b, std::size_t at) {
  return (Big16(b, at) << 16) | Big16(b, at + 2);
}
std::int64_t Little32(const std::vector<std::byte>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | std::to_integer<std::uint32_t>(b[at + k]);
  return static_cast<std::int32_t>(v);
}

// The width and height a PNG, JPEG or BMP header declares, before anything is decoded (a
// decoder allocates what the header says); nullopt where the header is truncated or has no
// size (the decoder then refuses the file).
std::optional<std::pair<std::int64_t, std::int64_t>> DeclaredSize(ImageFormat format,
                                                                  const std::vector<std::byte>& b) {
  if (format == ImageFormat::kPng) {
    if (b.size() < 24) return std::nullopt;
    return std::pair<std::int64_t, std::int64_t>{Big32(b, 16), Big32(b, 20)};
  }
  if (format == ImageFormat::kBmp) {
    if (b.size() < 26) return std::nullopt;
    if (Little32(b, 14) == 12)  // OS/2 BITMAPCOREHEADER: 16-bit width and height
      return std::pair<std::int64_t, std::int64_t>{Little32(b, 18) & 0xffff,
                                                   (Little32(b, 18) >> 16) & 0xffff};
    return std::pair<std::int64_t, std::int64_t>{std::abs(Little32(b, 18)),
                                                 std::abs(Little32(b, 22))};
  }
  // JPEG: the first start-of-frame segment (SOF0…SOF15 but DHT, JPG and DAC) holds the size.
  std::size_t at = 2;
  while (at + 4 <= b.size()) {
    if (std::to_integer<int>(b[at]) != 0xff) return std::nullopt;
    const int marker = std::to_integer<int>(b[at + 1]);
    if (marker == 0xff) {  // fill byte
      ++at;
      continue;
    }
    const std::size_t length = Big16(b, at + 2);
    if (marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc) {
      if (at + 9 > b.size()) return std::nullopt;
      return std::pair<std::int64_t, std::int64_t>{Big16(b, at + 7), Big16(b, at + 5)};
    }
    if (marker == 0xd9 || marker == 0xda || length < 2) return std::nullopt;  // no frame first
    at += 2 + length;
  }
  return std::nullopt;
}

}  // namespace

std::optional<ImageFormat> FormatOfName(const fs::path& path) {
  const std::string ext = Lower(path.extension().string());
  if (ext == ".tif" || ext == ".tiff") return ImageFormat::kTiff;
  if (ext == ".png") return ImageFormat::kPng;
  if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::kJpeg;
  if (ext == ".bmp") return ImageFormat::kBmp;
  return std::nullopt;
}

TiffImage ReadImageFile(const fs::path& path) {
  if (!fs::is_regular_file(path)) ThrowFileError(path, "file does not exist");
  const std::vector<std::byte> bytes = ReadFileBytes(path);
  const std::optional<ImageFormat> named = FormatOfName(path), is = FormatOfBytes(bytes);
  if (!is) ThrowFileError(path, "is not a TIFF, PNG, JPEG or BMP image (by its first bytes)");
  if (named && *named != *is)
    ThrowFileError(path, "is a " + std::string(ToString(*is)) + " image named " +
                             path.extension().string() + " (a re-saved copy? import the original)");
  if (*is == ImageFormat::kTiff) return ReadTiff(path);
  if (const auto size = DeclaredSize(*is, bytes)) {
    const auto [width, height] = *size;
    if (width > kMostImageSide || height > kMostImageSide)
      ThrowFileError(path, fmt::format("declares {}x{} pixels; at most {} per side", width, height,
                                       kMostImageSide));
    // The most a decode takes: 16-bit RGBA, and the grey copy made of it.
    if (10.0 * static_cast<double>(width) * static_cast<double>(height) >
        static_cast<double>(AvailableMemoryBytes()))
      ThrowFileError(
          path, fmt::format("of {}x{} pixels does not fit in the memory available", width, height));
  }
  cv::Mat raw;
  try {
    raw = cv::imdecode(
        cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::byte*>(bytes.data())),
        cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    ThrowFileError(path, std::string("not a readable image: ") + e.what());
  }
  if (raw.empty()) ThrowFileError(path, "not a readable image (corrupt or truncated)");
  if (raw.depth() != CV_8U && raw.depth() != CV_16U)
    ThrowFileError(path, "has samples of another kind than 8- or 16-bit integers");
  const int channels = raw.channels();
  if (channels != 1 && channels != 3 && channels != 4)
    ThrowFileError(path, std::to_string(channels) + " channels; expected grey");
  // A JPEG of grey pixels saved in colour is grey only up to its compression.
  const int tolerance = *is == ImageFormat::kJpeg && raw.depth() == CV_8U ? 3 : 0;
  TiffImage image;
  image.width = raw.cols;
  image.height = raw.rows;
  image.bits = raw.depth() == CV_16U ? 16 : 8;
  image.pixels.resize(static_cast<std::size_t>(raw.cols) * raw.rows);
  for (int r = 0; r < raw.rows; ++r) {
    for (int c = 0; c < raw.cols; ++c) {
      int v[4] = {0, 0, 0, 255};
      for (int k = 0; k < channels; ++k)
        v[k] = image.bits == 16 ? raw.ptr<std::uint16_t>(r)[c * channels + k]
                                : raw.ptr<std::uint8_t>(r)[c * channels + k];
      if (channels >= 3 && (std::abs(v[0] - v[1]) > tolerance ||
                            std::abs(v[1] - v[2]) > tolerance || std::abs(v[0] - v[2]) > tolerance))
        ThrowFileError(path, "is a colour image (pixel " + std::to_string(c) + "," +
                                 std::to_string(r) + " is not grey); detector images are grey");
      image.pixels[static_cast<std::size_t>(r) * raw.cols + c] =
          static_cast<std::uint16_t>(channels >= 3 ? (v[0] + v[1] + v[2] + 1) / 3 : v[0]);
    }
  }
  return image;
}

void WriteExportedImage(const fs::path& path, ImageFormat format, const TiffImage& image) {
  if (format == ImageFormat::kTiff) {
    WriteTiff(path, image);
    return;
  }
  cv::Mat mat(image.height, image.width, CV_8UC1);
  for (int r = 0; r < image.height; ++r)
    for (int c = 0; c < image.width; ++c)
      mat.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(
          image.bits == 16 ? image.at(r, c) / 257 : std::min<int>(image.at(r, c), 255));
  const std::vector<int> params = format == ImageFormat::kJpeg
                                      ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 95}
                                      : std::vector<int>{};
  std::vector<std::uint8_t> encoded;
  const std::string ext = format == ImageFormat::kPng    ? ".png"
                          : format == ImageFormat::kJpeg ? ".jpg"
                                                         : ".bmp";
  if (!cv::imencode(ext, mat, encoded, params)) ThrowFileError(path, "cannot encode");
  WriteFileAtomically(
      path, std::span(reinterpret_cast<const std::byte*>(encoded.data()), encoded.size()));
}

}  // namespace semfield
