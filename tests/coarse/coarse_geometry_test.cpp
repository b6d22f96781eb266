#include "semfield/coarse/coarse_geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "semfield/io/npy.h"
#include "semfield/io/npz.h"
#include "semfield/physics/bse_model.h"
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

  // The detector guess is near the simulator's Φ̄ where the surface's normals lie (up to 45°
  // incidence): on a terrace c and e are nearly collinear (cos θ ≈ 1), so the model's values
  // are compared, not its parameters. SPEC's start is off by Φ̄ itself (d = e = 0, c = 0.5).
  ASSERT_TRUE(dataset.manifest.detector_guess);
  const DetectorGuess& guess = *dataset.manifest.detector_guess;
  std::ifstream in(dir / "sim" / "truth" / "bse_parameters.json");
  const nlohmann::json truth_json = nlohmann::json::parse(in);
  BseParameters truth = BseParameters::Initial(4), guessed = BseParameters::Initial(4);
  truth.c = truth_json["c"].get<std::vector<double>>();
  truth.d = truth_json["d"].get<std::vector<double>>();
  truth.e = truth_json["e"].get<std::vector<double>>();
  for (int k = 0; k < 4; ++k) truth.p[k] = truth_json["p"][k].get<double>();
  guessed.c = guess.c;
  guessed.d = guess.d;
  guessed.e = guess.e;
  const BseForwardModel model(truth_azimuths);
  auto rms_from_truth = [&](const BseParameters& params) {
    double sum = 0;
    int n = 0;
    for (int q = 0; q < 4; ++q)
      for (double theta = 0; theta <= 45; theta += 5)
        for (double phi = -180; phi < 180; phi += 15, ++n) {
          const double diff = model.Evaluate(params, q, theta * std::numbers::pi / 180,
                                             phi * std::numbers::pi / 180) -
                              model.Evaluate(truth, q, theta * std::numbers::pi / 180,
                                             phi * std::numbers::pi / 180);
          sum += diff * diff;
        }
    return std::sqrt(sum / n);
  };
  const double from_guess = rms_from_truth(guessed);
  const double from_spec = rms_from_truth(BseParameters::Initial(4));
  std::printf("detector model RMS from the truth: guess %.4f, SPEC start %.4f\n", from_guess,
              from_spec);
  EXPECT_LT(from_guess, 0.2 * from_spec);
}

}  // namespace
}  // namespace semfield
