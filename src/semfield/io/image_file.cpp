#include "semfield/io/image_file.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"

namespace semfield {

ByteImage ReadGreyImage(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) ThrowFileError(path, "file does not exist");
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (raw.empty()) ThrowFileError(path, "not a readable image (corrupt or unsupported format)");
  if (raw.depth() != CV_8U) {
    ThrowFileError(
        path, "has " + std::to_string(8 * raw.elemSize1()) + "-bit samples; expected 8-bit grey");
  }
  cv::Mat grey;
  if (raw.channels() == 1) {
    grey = raw;
  } else if (raw.channels() == 3) {
    cv::cvtColor(raw, grey, cv::COLOR_BGR2GRAY);
  } else if (raw.channels() == 4) {
    cv::cvtColor(raw, grey, cv::COLOR_BGRA2GRAY);
  } else {
    ThrowFileError(path, "has " + std::to_string(raw.channels()) + " channels; expected grey");
  }
  ByteImage image(grey.rows, grey.cols);
  for (int r = 0; r < grey.rows; ++r)
    std::copy_n(grey.ptr<std::uint8_t>(r), grey.cols, image.data() + r * grey.cols);
  return image;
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
