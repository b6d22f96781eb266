// A single-view photometric stereo run (baseline/photometric_stereo.h) on a tiny dataset the
// bytes make: the first bytes choose the size (2–17 px a side), the detector, whether the
// view has coarse depth (a dataset imported with cameras only has none: that crashed), the
// view asked for and the options; the rest fill the segment images, then the depth (one byte
// per pixel: NaN, 0, or a depth near the camera's). A mesh, or an InputError.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "fuzz_support.h"
#include "sample_dataset.h"
#include "semfield/baseline/photometric_stereo.h"
#include "semfield/core/error.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 6) return 0;
  std::size_t at = 0;
  auto next = [&]() -> std::uint8_t { return at < size ? data[at++] : 0; };
  semfield::testing::SampleOptions sample;
  sample.width = 2 + next() % 16;
  sample.height = 2 + next() % 16;
  sample.views = 1;
  const std::uint8_t flags = next();
  sample.detector = flags & 1 ? semfield::DetectorType::k3Q : semfield::DetectorType::k4Q;
  sample.se = false;
  semfield::Dataset dataset = semfield::testing::MakeSampleDataset(sample);
  semfield::View& view = dataset.views.front();
  if (flags & 2) {  // cameras only
    view.depth.resize(0, 0);
    view.confidence.resize(0, 0);
  }
  if (flags & 4)  // azimuths of the user's (two may coincide: a degenerate detector)
    for (double& azimuth : dataset.manifest.segment_azimuths_deg) azimuth = next() * 360.0 / 256;
  semfield::PhotometricStereoOptions options;
  options.view = next() % 3;  // 0: the top view; 2 does not exist
  options.min_signal = next() / 255.0;
  options.max_slope = flags & 8 ? std::numeric_limits<double>::quiet_NaN() : 0.1 + next() / 16.0;
  for (semfield::ByteImage& image : view.segments)
    for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] = next();
  for (Eigen::Index i = 0; i < view.depth.size(); ++i) {
    const std::uint8_t b = next();
    if (b == 0)
      view.depth.data()[i] = std::numeric_limits<float>::quiet_NaN();
    else if (b == 1)
      view.depth.data()[i] = 0;
    else
      view.depth.data()[i] *= 0.5f + b / 255.0f;
  }
  try {
    const semfield::PhotometricStereoResult result = semfield::PhotometricStereo(dataset, options);
    for (const Eigen::Vector3d& v : result.mesh.vertices)
      if (!v.allFinite()) __builtin_trap();  // a mesh vertex that is not a number is a bug
  } catch (const semfield::InputError&) {
  }
  return 0;
}
