#pragma once
// A small analytic dataset for io tests: a hemisphere on a plane seen from stage poses.
#include "semfield/io/dataset.h"

namespace semfield::testing {

struct SampleOptions {
  int width = 24;
  int height = 16;
  int views = 5;  // the first `views` of a ±10° series, 5° steps
  DetectorType detector = DetectorType::k4Q;
  Projection projection = Projection::kOrthographic;
  bool se = true;
};

Dataset MakeSampleDataset(const SampleOptions& options = {});

}  // namespace semfield::testing
