#include "semfield/coarse/coarse_geometry.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "semfield/io/npy.h"
#include "semfield/io/npz.h"
#include "semfield/sim/simulate.h"
#include "semfield/sim/specimens.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

// The simulated terrace with its coarse depth taken away and its azimuths forgotten:
// coarse geometry from its own images gives depth within a pixel of the truth over most of
// every view, and the segments' azimuths within 3°.
TEST(CoarseGeometry, SimulatedTerraceFromItsImagesAlone) {
  testing::TempDir dir;
  // Larger than the closed-loop tests' terrace, with SE images: SIFT needs detail to find.
  SimulationOptions o;
  o.name = "terrace";
  o.specimen_class = SpecimenClass::kTPL;
  o.width = 192;
  o.height = 144;
  o.stage.tilt_min_deg = -40;
  o.stage.tilt_max_deg = 40;
  o.stage.tilt_step_deg = 10;
  o.shadow_rays_per_segment = 16;
  SpecimenOptions specimen;
  specimen.azimuth_segments = 128;
  Simulate(MakeSpecimen(ProceduralSpecimen::kTerrace, specimen), o, dir / "sim");
  Dataset dataset = ReadDataset(dir / "sim");
  const std::vector<double> truth_azimuths = dataset.manifest.segment_azimuths_deg;
  dataset.manifest.segment_azimuths_deg = {0, 0, 0, 0};
  dataset.manifest.segment_azimuths_source = AzimuthSource::kDefault;
  for (View& v : dataset.views) {
    v.depth.resize(0, 0);
    v.confidence.resize(0, 0);
  }
  CoarseOptions options;
  options.azimuth_stride = 1;
  options.stereo.downsample = 1;  // the default halves 1024-wide images; these are 192 wide
  // (At this size SIFT finds few tracks: the depth range comes from the views' common centre.)
  const CoarseReport report = BuildCoarseGeometry(dataset, options);

  const double pixel = dataset.views[0].camera.PixelSizeX();
  std::vector<double> errors;
  int truth_pixels = 0;
  for (const View& v : dataset.views) {
    const NpzArchive truth = ReadNpz(dir / "sim" / "truth" / (ViewFileStem(v.index) + ".npz"));
    const FloatImage depth = ToFloatImage(RequireArray(truth, "depth_map", "truth"), "truth");
    for (Eigen::Index i = 0; i < depth.size(); ++i) {
      if (!std::isfinite(depth.data()[i])) continue;
      ++truth_pixels;
      if (std::isfinite(v.depth.data()[i]))
        errors.push_back(std::abs(v.depth.data()[i] - depth.data()[i]) / pixel);
    }
  }
  ASSERT_FALSE(errors.empty());
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.5);       // median, pixels
  EXPECT_LT(errors[errors.size() * 9 / 10], 2.0);  // 90th percentile
  EXPECT_GT(static_cast<double>(errors.size()) / truth_pixels, 0.8);

  ASSERT_TRUE(report.azimuths);
  EXPECT_EQ(dataset.manifest.segment_azimuths_source, AzimuthSource::kEstimated);
  for (std::size_t q = 0; q < truth_azimuths.size(); ++q)
    EXPECT_LT(std::abs(std::remainder(dataset.manifest.segment_azimuths_deg[q] - truth_azimuths[q],
                                      360.0)),
              3.0)
        << "Q" << q + 1 << ": " << dataset.manifest.segment_azimuths_deg[q];
}

}  // namespace
}  // namespace semfield
