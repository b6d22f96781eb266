#pragma once
// The small simulated pollen grain the particle tests share: 96×72 px, 4Q-BSE, 64 shadow
// rays per segment, no SE images, with ground truth. Its tall body shadows the substrate
// around it and hides the space under it.
#include <filesystem>
#include <vector>

#include "semfield/sim/simulate.h"

namespace semfield::testing {

void SimulateSmallPollen(const std::filesystem::path& folder, const std::vector<ViewTilt>& views);

}  // namespace semfield::testing
