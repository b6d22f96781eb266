#include "semfield/io/image_file.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semfield/core/error.h"
#include "semfield/core/memory_budget.h"
#include "semfield/io/atomic_file.h"

namespace semfield {

namespace {

constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

std::uint32_t BigEndian32(const std::byte* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | std::to_integer<std::uint32_t>(p[i]);
  return v;
}

// What a file that is not a PNG is, from its first bytes, for the message.
std::string FormatOf(std::span<const std::byte> bytes) {
  auto starts = [&](std::initializer_list<int> magic) {
    if (bytes.size() < magic.size()) return false;
    std::size_t i = 0;
    for (int m : magic)
      if (std::to_integer<int>(bytes[i++]) != m) return false;
    return true;
  };
  if (starts({0xff, 0xd8, 0xff})) return "a JPEG file";
  if (starts({'I', 'I', 42, 0}) || starts({'M', 'M', 0, 42})) return "a TIFF file";
  if (starts({'B', 'M'})) return "a BMP file";
  if (starts({'G', 'I', 'F', '8'})) return "a GIF file";
  return "not a PNG file";
}

}  // namespace

ByteImage DecodeGreyImage(std::span<const std::byte> bytes, const std::string& what) {
  auto fail = [&](const std::string& problem) -> void { throw InputError(what + ": " + problem); };
  if (bytes.empty()) fail("empty file (0 bytes), not a PNG image");
  // A BSE image must be lossless: a JPEG (or anything else) named .png is refused, not
  // decoded.
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kPngSignature, 8) != 0)
    fail("is " + FormatOf(bytes) + ", expected a PNG image (8-bit grey, lossless)");
  // The size the header declares must fit in memory before the pixels are inflated.
  if (bytes.size() < 33 || BigEndian32(bytes.data() + 12) != 0x49484452)  // "IHDR"
    fail("PNG header (IHDR) missing or truncated");
  const std::uint32_t width = BigEndian32(bytes.data() + 16),
                      height = BigEndian32(bytes.data() + 20);
  if (width == 0 || height == 0 || width > kMostImageSide || height > kMostImageSide) {
    fail("PNG declares " + std::to_string(width) + "x" + std::to_string(height) +
         " pixels; at most " + std::to_string(kMostImageSide) + " per side");
  }
  const double decoded = 4.0 * width * height;  // the most a decode takes: 8-bit RGBA
  if (decoded > static_cast<double>(AvailableMemoryBytes()))
    fail("PNG of " + std::to_string(width) + "x" + std::to_string(height) +
         " pixels does not fit in the memory available");
  cv::Mat raw;
  try {
    raw = cv::imdecode(
        cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::byte*>(bytes.data())),
        cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(std::string("not a readable PNG image: ") + e.what());
  }
  if (raw.empty()) fail("not a readable PNG image (corrupt or truncated)");
  if (raw.depth() != CV_8U)
    fail("has " + std::to_string(8 * raw.elemSize1()) + "-bit samples; expected 8-bit grey");
  if (raw.channels() == 1) {
    ByteImage image(raw.rows, raw.cols);
    for (int r = 0; r < raw.rows; ++r)
      std::copy_n(raw.ptr<std::uint8_t>(r), raw.cols, image.data() + r * raw.cols);
    return image;
  }
  if (raw.channels() != 3 && raw.channels() != 4)
    fail("has " + std::to_string(raw.channels()) + " channels; expected grey");
  // A colour or palette PNG of grey pixels (some microscopes save those) is its grey; real
  // colour, or transparency, is not a detector signal.
  const int channels = raw.channels();
  ByteImage image(raw.rows, raw.cols);
  for (int r = 0; r < raw.rows; ++r) {
    const std::uint8_t* px = raw.ptr<std::uint8_t>(r);
    for (int c = 0; c < raw.cols; ++c, px += channels) {
      if (px[0] != px[1] || px[1] != px[2]) {
        fail("is a colour image (pixel " + std::to_string(c) + "," + std::to_string(r) +
             " is not grey); BSE and SE images must be grey");
      }
      if (channels == 4 && px[3] != 255) {
        fail("has transparent pixels (pixel " + std::to_string(c) + "," + std::to_string(r) +
             "); BSE and SE images must be opaque grey");
      }
      image(r, c) = px[0];
    }
  }
  return image;
}

std::pair<int, int> ReadPngSize(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, "cannot open for reading");
  std::vector<std::byte> header(33);
  in.read(reinterpret_cast<char*>(header.data()), 33);
  if (in.gcount() < 33 || std::memcmp(header.data(), kPngSignature, 8) != 0 ||
      BigEndian32(header.data() + 12) != 0x49484452)
    ThrowFileError(path, "is not a PNG image");
  const std::uint32_t width = BigEndian32(header.data() + 16),
                      height = BigEndian32(header.data() + 20);
  if (width == 0 || height == 0 || width > kMostImageSide || height > kMostImageSide)
    ThrowFileError(path, "PNG declares an implausible size");
  return {static_cast<int>(width), static_cast<int>(height)};
}

ByteImage ReadGreyImage(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) ThrowFileError(path, "file does not exist");
  return DecodeGreyImage(ReadFileBytes(path), path.string());
}

namespace {

void EncodeAtomically(const std::filesystem::path& path, const cv::Mat& mat) {
  std::vector<uchar> encoded;
  const std::string ext = path.extension().string();
  if (!cv::imencode(ext.empty() ? ".png" : ext, mat, encoded))
    ThrowFileError(path, "cannot encode image");
  WriteFileAtomically(path, std::as_bytes(std::span(encoded.data(), encoded.size())));
}

}  // namespace

void WriteGreyImage(const std::filesystem::path& path, const ByteImage& image) {
  const cv::Mat mat(static_cast<int>(image.rows()), static_cast<int>(image.cols()), CV_8UC1,
                    const_cast<std::uint8_t*>(image.data()));
  EncodeAtomically(path, mat);
}

void WriteRgbImage(const std::filesystem::path& path, int width, int height,
                   const std::vector<std::uint8_t>& rgb) {
  if (rgb.size() != static_cast<size_t>(width) * height * 3)
    throw std::logic_error("WriteRgbImage: buffer size does not match the image size");
  const cv::Mat mat(height, width, CV_8UC3, const_cast<std::uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(mat, bgr, cv::COLOR_RGB2BGR);
  EncodeAtomically(path, bgr);
}

FloatImage PrepareBseImage(const ByteImage& image) {
  const cv::Mat src(static_cast<int>(image.rows()), static_cast<int>(image.cols()), CV_8UC1,
                    const_cast<std::uint8_t*>(image.data()));
  cv::Mat as_float, blurred;
  src.convertTo(as_float, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(as_float, blurred, cv::Size(3, 3), 1.0, 1.0, cv::BORDER_REFLECT_101);
  FloatImage out(image.rows(), image.cols());
  for (int r = 0; r < blurred.rows; ++r)
    std::copy_n(blurred.ptr<float>(r), blurred.cols, out.data() + r * blurred.cols);
  return out;
}

ByteImage ToByteImage(const FloatImage& image) {
  ByteImage out(image.rows(), image.cols());
  for (Eigen::Index i = 0; i < image.size(); ++i) {
    const float v = image.data()[i];
    out.data()[i] = std::isfinite(v)
                        ? static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f))
                        : 0;
  }
  return out;
}

}  // namespace semfield
