#pragma once
// Line charts and colour maps as PNG pictures (profiles, curves, height maps): axes with
// round-number ticks, labelled series, marked positions, colour and scale bars. Drawn with OpenCV's
// imgproc (anti-aliased lines, Hershey text), which the image I/O already uses; its fonts are
// ASCII, so labels spell µ as "u".
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "semfield/core/image.h"
#include "semfield/plot/picture.h"

namespace semfield {

struct ChartSeries {
  std::string label;         // in the legend; none if empty
  std::vector<double> x, y;  // a non-finite y breaks the line
  Rgb colour{31, 119, 180};
  int thickness = 2;     // line width, or the dots' radius
  bool markers = false;  // dots at the points (a scatter), no line
};

// A vertical line across the plot at x, labelled at its top (a step, a feature).
struct ChartMark {
  double x = 0;
  std::string label;
  Rgb colour{120, 120, 120};
};

struct LineChart {
  std::string title, x_label, y_label;
  std::vector<ChartSeries> series;
  std::vector<ChartMark> marks;
  int width = 1200, height = 600;  // px
};

// The axes span the data (finite points of every series) with a margin.
// std::invalid_argument for a chart with no finite point or a size under 200 × 150.
RgbPicture DrawLineChart(const LineChart& chart);
// The same written atomically (InputError naming the file if it cannot be written).
void WriteLineChart(const std::filesystem::path& path, const LineChart& chart);

// A map of values (a height map) in a perceptually uniform colour scale (viridis) with a
// labelled colour bar and, when `pixel_um` > 0, a scale bar; non-finite values grey.
// std::invalid_argument for an empty image or one with no finite value.
RgbPicture DrawColourMap(const FloatImage& values, const std::string& title,
                         const std::string& value_label, double pixel_um);
// The same written atomically.
void WriteColourMap(const std::filesystem::path& path, const FloatImage& values,
                    const std::string& title, const std::string& value_label, double pixel_um);

// Round tick values (steps of 1, 2 or 5 × 10^k) covering [lo, hi], at most `most` of them.
std::vector<double> NiceTicks(double lo, double hi, int most);

}  // namespace semfield
