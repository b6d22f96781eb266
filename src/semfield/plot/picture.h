#pragma once
// Pictures for people (the report's figures): RGB rasters, false-colour renditions of
// float maps, and labelled grids of them with a scale bar, written as PNG. Drawn with
// OpenCV's imgproc, as the charts are.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "semfield/core/image.h"

namespace semfield {

using Rgb = std::array<std::uint8_t, 3>;

// Row-major, 3 bytes per pixel (R, G, B).
struct RgbPicture {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;

  bool Empty() const { return width == 0 || height == 0; }
};

// Values in [lo, hi] as grey (lo black) or in viridis; NaN as `missing`.
RgbPicture GreyPicture(const FloatImage& values, float lo, float hi, Rgb missing = {90, 60, 60});
RgbPicture ViridisPicture(const FloatImage& values, float lo, float hi,
                          Rgb missing = {160, 160, 160});
// A world normal map as RGB = (n + 1)/2 (NaN grey).
RgbPicture NormalPicture(const std::array<FloatImage, 3>& normal);

// Pictures in rows and columns, each scaled to `cell_width` (0: as they are; pictures of
// one grid should share their size), column labels above, row labels to the left, a
// title, labels in the cells' corners, and, when `pixel_um` > 0 (the pictures' own pixel size), a
// scale bar under them. An empty cell stays blank.
struct PictureGrid {
  std::string title;
  int columns = 1;
  std::vector<RgbPicture> cells;  // row-major
  std::vector<std::string> column_labels, row_labels;
  std::vector<std::string> cell_labels;  // in each cell's top-left corner (row-major)
  int cell_width = 0;
  double pixel_um = 0;
  std::string note;  // one line under the grid (what the colours mean)
};
// std::invalid_argument for no cells, columns < 1 or labels that outnumber the grid.
RgbPicture DrawPictureGrid(const PictureGrid& grid);

// Atomic; InputError naming the file if it cannot be encoded or written.
void WritePng(const std::filesystem::path& path, const RgbPicture& picture);

}  // namespace semfield
