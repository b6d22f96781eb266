#pragma once
// The small simulated TPL terrace the closed-loop tests share: 96×72 px, 4Q-BSE, 16 shadow
// rays per segment, no SE images, with ground truth.
#include <filesystem>
#include <vector>

#include "semfield/sim/simulate.h"

namespace semfield::testing {

// Writes the dataset into `folder`, seen from the stage plan `stage`, or from `views` if any.
void SimulateSmallTerrace(const std::filesystem::path& folder, const StagePlanOptions& stage,
                          const std::vector<ViewTilt>& views = {});

}  // namespace semfield::testing
