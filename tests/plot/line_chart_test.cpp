#include "semfield/plot/line_chart.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "support/temp_dir.h"

namespace semfield {
namespace {

TEST(NiceTicks, AreRoundNumbersCoveringTheRange) {
  const std::vector<double> a = NiceTicks(0, 1, 6);
  ASSERT_EQ(a.size(), 6u);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(a[k], 0.2 * k, 1e-12);
  EXPECT_EQ(NiceTicks(-0.37, 2.1, 5), (std::vector<double>{0, 0.5, 1, 1.5, 2}));
  EXPECT_EQ(NiceTicks(-0.37, 2.1, 4), (std::vector<double>{0, 1, 2}));
  // The finest round step within `most`: 0.2 here, not the 0.5 that a step of at least
  // (hi − lo)/(most − 1) would give.
  EXPECT_EQ(NiceTicks(0.05, 0.85, 5).size(), 4u);
  const std::vector<double> b = NiceTicks(12.3, 12.9, 4);
  ASSERT_EQ(b.size(), 3u);
  EXPECT_NEAR(b[0], 12.4, 1e-9);
  EXPECT_NEAR(b[2], 12.8, 1e-9);
  EXPECT_THROW(NiceTicks(1, 1, 5), std::invalid_argument);
}

// Rows of the picture where a pixel has the colour (B, G, R) `bgr`.
std::vector<int> RowsWith(const cv::Mat& image, const cv::Vec3b& bgr) {
  std::vector<int> rows;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      if (image.at<cv::Vec3b>(r, c) == bgr) {
        rows.push_back(r);
        break;
      }
    }
  }
  return rows;
}

TEST(LineChart, DrawsEachSeriesWhereItsValuesAre) {
  testing::TempDir dir;
  LineChart chart;
  chart.title = "profile";
  chart.x_label = "distance (µm)";
  chart.y_label = "height (µm)";
  const ChartSeries high{"high", {0, 10}, {1, 1}, {0, 0, 255}, 3};                 // blue
  const ChartSeries low{"", {0, 5, 6, 7, 10}, {0, 0, NAN, 0, 0}, {255, 0, 0}, 3};  // red
  chart.series = {high, low};
  const auto path = dir.path() / "chart.png";
  WriteLineChart(path, chart);
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(image.cols, 1200);
  ASSERT_EQ(image.rows, 600);
  // Pure colours appear only on the lines' centres (anti-aliasing blends their edges).
  const cv::Vec3b blue(255, 0, 0), red(0, 0, 255);  // OpenCV's B, G, R
  const std::vector<int> blue_rows = RowsWith(image, blue), red_rows = RowsWith(image, red);
  ASSERT_FALSE(blue_rows.empty());
  ASSERT_FALSE(red_rows.empty());
  // y = 1 lies above y = 0, the two spanning the plot's height less the 5 % margins.
  EXPECT_LT(blue_rows.back(), red_rows.front());
  EXPECT_GT(red_rows.front() - blue_rows.back(), 400);
  auto count = [&](int row, int from, int to, const cv::Vec3b& colour) {
    int n = 0;
    for (int c = from; c < to; ++c) n += image.at<cv::Vec3b>(row, c) == colour;
    return n;
  };
  // Across the plot (x = 0…10 over columns 80…1180), broken by the gap between x = 5 and 7.
  const int red_row = red_rows.front();
  EXPECT_GT(count(red_row, 80, 80 + 550, red), 500);
  EXPECT_EQ(count(red_row, 80 + 560, 80 + 760, red), 0);
  EXPECT_GT(count(red_row, 80 + 770, 1180, red), 300);
  int most_blue = 0;  // the legend's swatch is blue too: the line is the longest blue row
  for (const int r : blue_rows) most_blue = std::max(most_blue, count(r, 80, 1180, blue));
  EXPECT_GT(most_blue, 1000);
  EXPECT_THROW(WriteLineChart(dir.path() / "empty.png", LineChart{}), std::invalid_argument);
}

TEST(ColourMap, LowToHighRunsAlongViridisAndGapsAreGrey) {
  testing::TempDir dir;
  FloatImage ramp(50, 100);
  for (int r = 0; r < 50; ++r)
    for (int c = 0; c < 100; ++c) ramp(r, c) = 0.01f * c;  // 0 … 0.99 µm left to right
  ramp(25, 50) = NAN;
  const auto path = dir.path() / "map.png";
  WriteColourMap(path, ramp, "height map", "height (µm)", 0.1);
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  // Shown 5× (500 px wide) from column 20, row 40.
  ASSERT_EQ(image.cols, 20 + 500 + 130);
  ASSERT_EQ(image.rows, 40 + 250 + 50);
  const cv::Vec3b low = image.at<cv::Vec3b>(40 + 10, 20 + 2),
                  high = image.at<cv::Vec3b>(40 + 10, 20 + 497),
                  gap = image.at<cv::Vec3b>(40 + 25 * 5 + 2, 20 + 50 * 5 + 2);
  // Viridis runs from dark purple (blue > red) to yellow (red, green high, blue low).
  EXPECT_GT(low[0], low[2]);
  EXPECT_GT(high[2], 200);
  EXPECT_GT(high[1], 200);
  EXPECT_LT(high[0], 100);
  EXPECT_EQ(gap, cv::Vec3b(160, 160, 160));
  EXPECT_THROW(WriteColourMap(dir.path() / "x.png", FloatImage(), "", "", 0),
               std::invalid_argument);
}

}  // namespace
}  // namespace semfield
