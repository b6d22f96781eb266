#pragma once
// What the plot module's pictures share, drawn with OpenCV: the font and its ASCII spelling,
// the inks, the scale bar, and the conversions between OpenCV's BGR matrices and RgbPicture.
// Internal to the module.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "semfield/plot/picture.h"

namespace semfield::plot_detail {

inline constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
inline constexpr double kTextScale = 0.5;
inline const cv::Scalar kInk(30, 30, 30), kGrid(225, 225, 225), kPaper(255, 255, 255);

inline cv::Scalar Bgr(const Rgb& c) { return cv::Scalar(c[2], c[1], c[0]); }

// Hershey fonts draw ASCII only: the units and symbols the charts use, spelled out.
inline std::string Ascii(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = text[i];
    if (c < 0x80) {
      out += text[i];
    } else if (text.compare(i, 2, "µ") == 0) {
      out += 'u', ++i;
    } else if (text.compare(i, 2, "°") == 0) {
      out += " deg", ++i;
    } else if (text.compare(i, 3, "−") == 0) {
      out += '-', i += 2;
    } else if (text.compare(i, 2, "ψ") == 0) {
      out += "psi", ++i;
    } else if (text.compare(i, 2, "θ") == 0) {
      out += "theta", ++i;
    } else {
      out += '?';
      while (i + 1 < text.size() && (static_cast<unsigned char>(text[i + 1]) & 0xC0) == 0x80) ++i;
    }
  }
  return out;
}

inline void Text(cv::Mat& image, const std::string& text, cv::Point at, double scale = kTextScale,
                 const cv::Scalar& colour = kInk) {
  cv::putText(image, Ascii(text), at, kFont, scale, colour, 1, cv::LINE_AA);
}

inline cv::Size TextSize(const std::string& text, double scale = kTextScale) {
  int baseline = 0;
  return cv::getTextSize(Ascii(text), kFont, scale, 1, &baseline);
}

// Decimal places that tell ticks `step` apart.
inline int Decimals(double step) {
  return std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
}

// A scale bar starting at `at`: the largest 1, 2 or 5 × 10^k µm within a quarter of the
// picture's `width_px` source pixels of `pixel_um`, drawn `zoom` times enlarged.
inline void DrawScaleBar(cv::Mat& image, cv::Point at, int width_px, double pixel_um, double zoom) {
  const double width_um = width_px * pixel_um;
  const double decade = std::pow(10.0, std::floor(std::log10(width_um / 4)));
  double length = decade;
  for (const double m : {2.0, 5.0})
    if (m * decade <= width_um / 4) length = m * decade;
  const int length_px = static_cast<int>(std::lround(length / pixel_um * zoom));
  cv::line(image, at, {at.x + length_px, at.y}, kInk, 3);
  Text(image, fmt::format("{:g} um", length), {at.x + length_px + 8, at.y + 5});
}

inline RgbPicture FromBgr(const cv::Mat& bgr) {
  RgbPicture out{bgr.cols, bgr.rows, std::vector<std::uint8_t>(3 * bgr.total())};
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, out.rgb.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return out;
}

inline cv::Mat ToBgr(const RgbPicture& picture) {
  const cv::Mat rgb(picture.height, picture.width, CV_8UC3,
                    const_cast<std::uint8_t*>(picture.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

}  // namespace semfield::plot_detail
