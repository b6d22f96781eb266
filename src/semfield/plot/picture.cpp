#include "semfield/plot/picture.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/plot/drawing.h"

namespace semfield {

using namespace plot_detail;

namespace {

// Values in [lo, hi] to 0…255 and where they are finite.
void Quantise(const FloatImage& values, float lo, float hi, cv::Mat& level, cv::Mat& valid) {
  const int rows = static_cast<int>(values.rows()), cols = static_cast<int>(values.cols());
  level.create(rows, cols, CV_8UC1);
  valid.create(rows, cols, CV_8UC1);
  const float scale = hi > lo ? 255.0f / (hi - lo) : 0.0f;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const float v = values(r, c);
      valid.at<std::uint8_t>(r, c) = std::isfinite(v) ? 255 : 0;
      level.at<std::uint8_t>(r, c) =
          std::isfinite(v)
              ? static_cast<std::uint8_t>(std::clamp(std::lround((v - lo) * scale), 0L, 255L))
              : 0;
    }
}

}  // namespace

RgbPicture GreyPicture(const FloatImage& values, float lo, float hi, Rgb missing) {
  cv::Mat level, valid, bgr;
  Quantise(values, lo, hi, level, valid);
  cv::cvtColor(level, bgr, cv::COLOR_GRAY2BGR);
  bgr.setTo(Bgr(missing), valid == 0);
  return FromBgr(bgr);
}

RgbPicture ViridisPicture(const FloatImage& values, float lo, float hi, Rgb missing) {
  cv::Mat level, valid, bgr;
  Quantise(values, lo, hi, level, valid);
  cv::applyColorMap(level, bgr, cv::COLORMAP_VIRIDIS);
  bgr.setTo(Bgr(missing), valid == 0);
  return FromBgr(bgr);
}

RgbPicture NormalPicture(const std::array<FloatImage, 3>& normal) {
  const int rows = static_cast<int>(normal[0].rows()), cols = static_cast<int>(normal[0].cols());
  RgbPicture out{cols, rows, std::vector<std::uint8_t>(3 * static_cast<std::size_t>(rows) * cols)};
  for (int i = 0; i < rows * cols; ++i) {
    for (int k = 0; k < 3; ++k) {
      const float n = normal[k].data()[i];
      out.rgb[3 * i + k] =
          std::isfinite(n)
              ? static_cast<std::uint8_t>(std::clamp(std::lround(127.5f * (n + 1.0f)), 0L, 255L))
              : 128;
    }
  }
  return out;
}

RgbPicture DrawPictureGrid(const PictureGrid& grid) {
  if (grid.cells.empty() || grid.columns < 1)
    throw std::invalid_argument("DrawPictureGrid: needs cells and at least one column");
  const int columns = grid.columns;
  const int rows = static_cast<int>((grid.cells.size() + columns - 1) / columns);
  if (static_cast<int>(grid.column_labels.size()) > columns ||
      static_cast<int>(grid.row_labels.size()) > rows)
    throw std::invalid_argument("DrawPictureGrid: more labels than rows or columns");
  // Every cell takes the size of the first picture, scaled to cell_width.
  const auto first = std::find_if(grid.cells.begin(), grid.cells.end(),
                                  [](const RgbPicture& p) { return !p.Empty(); });
  if (first == grid.cells.end()) throw std::invalid_argument("DrawPictureGrid: all cells empty");
  const double zoom =
      grid.cell_width > 0 ? static_cast<double>(grid.cell_width) / first->width : 1.0;
  const int cw = static_cast<int>(std::lround(first->width * zoom));
  const int ch = static_cast<int>(std::lround(first->height * zoom));
  int left = 8;
  for (const std::string& label : grid.row_labels)
    left = std::max(left, TextSize(label).width + 16);
  const int gap = 6, title_h = grid.title.empty() ? 8 : 36;
  const int label_h = grid.column_labels.empty() ? 0 : 22;
  const int bottom = (grid.pixel_um > 0 ? 34 : 8) + (grid.note.empty() ? 0 : 22);
  cv::Mat image(title_h + label_h + rows * (ch + gap) + bottom, left + columns * (cw + gap) + 8,
                CV_8UC3, kPaper);
  if (!grid.title.empty()) Text(image, grid.title, {left, 25}, 0.6);
  for (std::size_t c = 0; c < grid.column_labels.size(); ++c) {
    const int x = left + static_cast<int>(c) * (cw + gap);
    const std::string& label = grid.column_labels[c];
    Text(image, label, {x + std::max(0, cw / 2 - TextSize(label).width / 2), title_h + 15});
  }
  for (std::size_t i = 0; i < grid.cells.size(); ++i) {
    const RgbPicture& cell = grid.cells[i];
    const int r = static_cast<int>(i) / columns, c = static_cast<int>(i) % columns;
    const cv::Rect target(left + c * (cw + gap), title_h + label_h + r * (ch + gap), cw, ch);
    if (cell.Empty()) continue;
    cv::Mat bgr = ToBgr(cell);
    if (bgr.cols != cw || bgr.rows != ch)
      cv::resize(bgr, bgr, {cw, ch}, 0, 0, cw > cell.width ? cv::INTER_NEAREST : cv::INTER_AREA);
    bgr.copyTo(image(target));
    // A hairline frame, so that a white picture (a mask) keeps its edge on the page.
    cv::rectangle(image, target, kGrid, 1);
    if (i < grid.cell_labels.size() && !grid.cell_labels[i].empty()) {
      const cv::Size size = TextSize(grid.cell_labels[i]);
      cv::rectangle(image, cv::Rect(target.x, target.y, size.width + 12, size.height + 12), kPaper,
                    cv::FILLED);
      Text(image, grid.cell_labels[i], {target.x + 6, target.y + size.height + 6});
    }
  }
  for (std::size_t r = 0; r < grid.row_labels.size(); ++r) {
    const int y = title_h + label_h + static_cast<int>(r) * (ch + gap) + ch / 2 + 5;
    Text(image, grid.row_labels[r], {8, y});
  }
  int y = title_h + label_h + rows * (ch + gap) + 14;
  if (grid.pixel_um > 0) {
    DrawScaleBar(image, {left, y}, first->width, grid.pixel_um, zoom);
    y += 26;
  }
  if (!grid.note.empty()) Text(image, grid.note, {left, y + 4}, 0.45);
  return FromBgr(image);
}

void WritePng(const std::filesystem::path& path, const RgbPicture& picture) {
  std::vector<unsigned char> png;
  if (picture.Empty() || !cv::imencode(".png", ToBgr(picture), png))
    ThrowFileError(path, "OpenCV could not encode the picture");
  WriteFileAtomically(path, std::as_bytes(std::span(png)));
}

}  // namespace semfield
