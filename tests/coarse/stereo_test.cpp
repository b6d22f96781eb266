#include "semfield/coarse/stereo.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "textured_scene.h"

namespace semfield {
namespace {

struct DepthErrors {
  double median = 0, coverage = 0;
};

// Median |stereo − truth| over pixels with both, and the share of true-depth pixels at least
// `border` from the image edge that stereo covers.
DepthErrors Compare(const FloatImage& stereo, const FloatImage& truth, int border) {
  std::vector<double> errors;
  int truth_pixels = 0;
  for (int r = border; r < truth.rows() - border; ++r)
    for (int c = border; c < truth.cols() - border; ++c) {
      if (!std::isfinite(truth(r, c))) continue;
      ++truth_pixels;
      if (std::isfinite(stereo(r, c))) errors.push_back(std::abs(stereo(r, c) - truth(r, c)));
    }
  DepthErrors e;
  if (errors.empty()) return e;
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  e.median = errors[errors.size() / 2];
  e.coverage = static_cast<double>(errors.size()) / truth_pixels;
  return e;
}

// A plane (the hemisphere far outside the field) and a hemisphere, orthographic and pinhole:
// the swept depth is right to half a pixel wherever it is given.
TEST(Stereo, PlaneAndSphereDepthToSubPixel) {
  for (const Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
    for (const double radius : {0.0, 25.0}) {
      SCOPED_TRACE(std::string(ToString(projection)) + (radius > 0 ? " sphere" : " plane"));
      const testing::TexturedScene scene =
          testing::MakeTexturedScene(projection, 128, 96, {-10, -5, 0, 5, 10}, radius);
      const std::vector<Eigen::Vector3d> points = testing::ScenePoints(radius, 40);
      std::vector<DepthRange> ranges;
      for (const View& v : scene.dataset.views) ranges.push_back(SweepRange(v.camera, points));
      for (const int downsample : {1, 2}) {
        StereoOptions options;
        options.neighbours = 4;
        options.downsample = downsample;
        const std::vector<StereoDepth> depth = SweepDepth(scene.dataset, ranges, options);
        for (const int v : {0, 2, 6}) {
          SCOPED_TRACE("view " + std::to_string(v + 1) + " at 1/" + std::to_string(downsample));
          ASSERT_EQ(depth[v].neighbours.size(), 4u);
          ASSERT_EQ(depth[v].depth.rows(), 96);
          const DepthErrors e = Compare(depth[v].depth, scene.depth[v], 8);
          // Pixels (1 scene unit each) of depth: at 5–10° between views, 0.05–0.1 px of
          // parallax.
          EXPECT_LT(e.median, 0.5 * downsample);
          EXPECT_GT(e.coverage, 0.7);
          EXPECT_GT(depth[v].confidence.maxCoeff(), 0.3f);
        }
      }
    }
  }
}

// A view whose neighbours disagree (its own image replaced by another texture) keeps almost
// no depth: the consistency check and the score threshold turn it into NaN, not wrong depth.
TEST(Stereo, UnmatchableImagesGiveNoDepth) {
  testing::TexturedScene scene =
      testing::MakeTexturedScene(Projection::kOrthographic, 96, 72, {-10, -5, 0, 5, 10}, 20);
  for (ByteImage& s : scene.dataset.views[2].segments)
    for (Eigen::Index i = 0; i < s.size(); ++i)
      s.data()[i] = static_cast<std::uint8_t>((i * 2654435761u >> 13) & 0xff);
  std::vector<DepthRange> ranges;
  for (const View& v : scene.dataset.views)
    ranges.push_back(SweepRange(v.camera, testing::ScenePoints(20, 40)));
  StereoOptions options;
  options.downsample = 1;
  const std::vector<StereoDepth> depth = SweepDepth(scene.dataset, ranges, options);
  EXPECT_LT(Compare(depth[2].depth, scene.depth[2], 4).coverage, 0.05);
  EXPECT_GT(Compare(depth[0].depth, scene.depth[0], 4).coverage, 0.5);
}

}  // namespace
}  // namespace semfield
