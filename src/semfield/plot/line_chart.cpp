#include "semfield/plot/line_chart.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/plot/drawing.h"

namespace semfield {

using namespace plot_detail;

std::vector<double> NiceTicks(double lo, double hi, int most) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || most < 2)
    throw std::invalid_argument("NiceTicks: needs a finite range and at least 2 ticks");
  // The finest step of 1, 2 or 5 × 10^k that leaves at most `most` ticks in the range.
  auto count = [&](double step) {
    return std::floor(hi / step + 1e-9) - std::ceil(lo / step - 1e-9) + 1;
  };
  const double decade = std::pow(10.0, std::floor(std::log10((hi - lo) / most)));
  constexpr double kMultiples[] = {1, 2, 5};
  double step = decade;
  for (int k = 1; count(step) > most; ++k)
    step = decade * std::pow(10.0, k / 3) * kMultiples[k % 3];
  std::vector<double> ticks;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; ++k)
    ticks.push_back(k * step == 0 ? 0.0 : k * step);  // no "-0"
  return ticks;
}

RgbPicture DrawLineChart(const LineChart& chart) {
  if (chart.width < 200 || chart.height < 150)
    throw std::invalid_argument("DrawLineChart: a chart needs at least 200 × 150 px");
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  for (const ChartSeries& s : chart.series) {
    if (s.x.size() != s.y.size()) throw std::invalid_argument("DrawLineChart: x and y differ");
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]), x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]), y_hi = std::max(y_hi, s.y[i]);
    }
  }
  if (!(x_lo <= x_hi)) throw std::invalid_argument("DrawLineChart: no finite point to draw");
  if (x_hi == x_lo) x_lo -= 0.5, x_hi += 0.5;
  if (y_hi == y_lo) y_lo -= 0.5, y_hi += 0.5;
  const double pad = 0.05 * (y_hi - y_lo);
  y_lo -= pad, y_hi += pad;

  cv::Mat image(chart.height, chart.width, CV_8UC3, kPaper);
  // The legend shares the top margin with the title, or takes a row under it when they
  // would overlap.
  int legend_width = 0;
  for (const ChartSeries& s : chart.series)
    if (!s.label.empty()) legend_width += TextSize(s.label).width + 50;
  const int title_width = TextSize(chart.title, 0.6).width;
  const bool legend_row = chart.width / 2 + title_width / 2 > chart.width - 20 - legend_width;
  const int top = legend_row ? 56 : 40, legend_y = legend_row ? 40 : 20;
  const cv::Rect area(80, top, chart.width - 80 - 20, chart.height - top - 55);
  auto px = [&](double x, double y) {
    return cv::Point2d(area.x + (x - x_lo) / (x_hi - x_lo) * area.width,
                       area.y + (y_hi - y) / (y_hi - y_lo) * area.height);
  };
  // Grid and tick labels.
  const std::vector<double> xt = NiceTicks(x_lo, x_hi, std::max(2, area.width / 100));
  const std::vector<double> yt = NiceTicks(y_lo, y_hi, std::max(2, area.height / 60));
  const int xd = xt.size() > 1 ? Decimals(xt[1] - xt[0]) : 2;
  const int yd = yt.size() > 1 ? Decimals(yt[1] - yt[0]) : 2;
  for (const double x : xt) {
    const int c = static_cast<int>(std::lround(px(x, y_lo).x));
    cv::line(image, {c, area.y}, {c, area.br().y}, kGrid, 1);
    const std::string label = fmt::format("{:.{}f}", x, xd);
    Text(image, label, {c - TextSize(label).width / 2, area.br().y + 18});
  }
  for (const double y : yt) {
    const int r = static_cast<int>(std::lround(px(x_lo, y).y));
    cv::line(image, {area.x, r}, {area.br().x, r}, kGrid, 1);
    const std::string label = fmt::format("{:.{}f}", y, yd);
    Text(image, label, {area.x - 8 - TextSize(label).width, r + 5});
  }
  cv::rectangle(image, area, kInk, 1);
  // Marks under the data, series over them.
  // Labels of close marks alternate between two rows.
  int last_label_end = -1, label_row = 0;
  for (const ChartMark& m : chart.marks) {
    if (m.x < x_lo || m.x > x_hi) continue;
    const int c = static_cast<int>(std::lround(px(m.x, y_lo).x));
    for (int r = area.y; r < area.br().y; r += 8)
      cv::line(image, {c, r}, {c, std::min(r + 4, area.br().y)}, Bgr(m.colour), 1);
    if (m.label.empty()) continue;
    label_row = c + 3 < last_label_end ? 1 - label_row : 0;
    Text(image, m.label, {c + 3, area.y + 14 + 14 * label_row}, 0.4, Bgr(m.colour));
    last_label_end = std::max(last_label_end, c + 3 + TextSize(m.label, 0.4).width);
  }
  cv::Mat plot = image(area);
  for (const ChartSeries& s : chart.series) {
    const cv::Point2d offset(area.x, area.y);
    if (s.markers) {
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        cv::circle(plot, cv::Point(px(s.x[i], s.y[i]) - offset), s.thickness, Bgr(s.colour),
                   cv::FILLED, cv::LINE_AA);
      }
      continue;
    }
    for (std::size_t i = 1; i < s.x.size(); ++i) {
      if (!std::isfinite(s.y[i - 1]) || !std::isfinite(s.y[i]) || !std::isfinite(s.x[i - 1]) ||
          !std::isfinite(s.x[i]))
        continue;
      // Sub-pixel positions (4 fractional bits) keep dense profiles smooth.
      const cv::Point2d a = (px(s.x[i - 1], s.y[i - 1]) - offset) * 16,
                        b = (px(s.x[i], s.y[i]) - offset) * 16;
      cv::line(plot, cv::Point(a), cv::Point(b), Bgr(s.colour), s.thickness, cv::LINE_AA, 4);
    }
  }
  // Legend: one row in the top margin, right-aligned, clear of the marks' labels.
  int right = area.br().x;
  for (auto s = chart.series.rbegin(); s != chart.series.rend(); ++s) {
    if (s->label.empty()) continue;
    const int x = right - TextSize(s->label).width;
    if (s->markers)
      cv::circle(image, {x - 18, legend_y}, std::max(3, s->thickness), Bgr(s->colour), cv::FILLED,
                 cv::LINE_AA);
    else
      cv::line(image, {x - 30, legend_y}, {x - 6, legend_y}, Bgr(s->colour), s->thickness,
               cv::LINE_AA);
    Text(image, s->label, {x, legend_y + 5});
    right = x - 50;
  }
  // Title and axis labels; the y label is drawn sideways into its own strip.
  Text(image, chart.title, {chart.width / 2 - TextSize(chart.title, 0.6).width / 2, 25}, 0.6);
  Text(image, chart.x_label,
       {area.x + area.width / 2 - TextSize(chart.x_label).width / 2, chart.height - 12});
  if (!chart.y_label.empty()) {
    const cv::Size size = TextSize(chart.y_label);
    cv::Mat strip(size.height + 8, size.width + 4, CV_8UC3, kPaper);
    Text(strip, chart.y_label, {2, size.height + 2});
    cv::rotate(strip, strip, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int top = std::max(0, area.y + area.height / 2 - strip.rows / 2);
    const cv::Rect target(4, top, strip.cols, std::min(strip.rows, chart.height - top));
    strip(cv::Rect(0, 0, target.width, target.height)).copyTo(image(target));
  }
  return FromBgr(image);
}

void WriteLineChart(const std::filesystem::path& path, const LineChart& chart) {
  WritePng(path, DrawLineChart(chart));
}

RgbPicture DrawColourMap(const FloatImage& values, const std::string& title,
                         const std::string& value_label, double pixel_um) {
  if (values.size() == 0) throw std::invalid_argument("DrawColourMap: empty image");
  float lo = INFINITY, hi = -INFINITY;
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (std::isfinite(values.data()[i]))
      lo = std::min(lo, values.data()[i]), hi = std::max(hi, values.data()[i]);
  }
  if (!(lo <= hi)) throw std::invalid_argument("DrawColourMap: no finite value");
  if (hi == lo) hi = lo + 1;
  const int rows = static_cast<int>(values.rows()), cols = static_cast<int>(values.cols());
  cv::Mat grey(rows, cols, CV_8UC1), valid(rows, cols, CV_8UC1);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const float v = values(r, c);
      valid.at<std::uint8_t>(r, c) = std::isfinite(v) ? 255 : 0;
      grey.at<std::uint8_t>(r, c) =
          std::isfinite(v) ? static_cast<std::uint8_t>(std::lround(255 * (v - lo) / (hi - lo))) : 0;
    }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_VIRIDIS);
  colour.setTo(cv::Scalar(160, 160, 160), valid == 0);
  // Large images are shown at most 1000 px wide; small ones enlarged to 500.
  const double zoom = cols > 1000 ? 1000.0 / cols : cols < 500 ? 500.0 / cols : 1.0;
  if (zoom != 1.0)
    cv::resize(colour, colour, {}, zoom, zoom, zoom > 1 ? cv::INTER_NEAREST : cv::INTER_AREA);
  const int top = 40, left = 20, bar = 24, right = 130, bottom = 50;
  cv::Mat image(colour.rows + top + bottom, colour.cols + left + right, CV_8UC3, kPaper);
  colour.copyTo(image(cv::Rect(left, top, colour.cols, colour.rows)));
  // Colour bar with ticks.
  const int bx = left + colour.cols + 16;
  cv::Mat ramp(colour.rows, 1, CV_8UC1), ramp_colour;
  for (int r = 0; r < colour.rows; ++r)
    ramp.at<std::uint8_t>(r, 0) =
        static_cast<std::uint8_t>(255 - 255 * r / std::max(1, colour.rows - 1));
  cv::applyColorMap(ramp, ramp_colour, cv::COLORMAP_VIRIDIS);
  cv::repeat(ramp_colour, 1, bar, image(cv::Rect(bx, top, bar, colour.rows)));
  cv::rectangle(image, cv::Rect(bx, top, bar, colour.rows), kInk, 1);
  const std::vector<double> ticks = NiceTicks(lo, hi, std::max(2, colour.rows / 50));
  const int decimals = ticks.size() > 1 ? Decimals(ticks[1] - ticks[0]) : 2;
  for (const double v : ticks) {
    const int r = top + static_cast<int>(std::lround((hi - v) / (hi - lo) * (colour.rows - 1)));
    cv::line(image, {bx + bar, r}, {bx + bar + 4, r}, kInk, 1);
    Text(image, fmt::format("{:.{}f}", v, decimals), {bx + bar + 7, r + 5});
  }
  Text(image, value_label, {bx - 6, top - 10});
  // Scale bar: a round length near a fifth of the width.
  if (pixel_um > 0) DrawScaleBar(image, {left, top + colour.rows + 22}, cols, pixel_um, zoom);
  Text(image, title, {left, 25}, 0.6);
  return FromBgr(image);
}

void WriteColourMap(const std::filesystem::path& path, const FloatImage& values,
                    const std::string& title, const std::string& value_label, double pixel_um) {
  WritePng(path, DrawColourMap(values, title, value_label, pixel_um));
}

}  // namespace semfield
