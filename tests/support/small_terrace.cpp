#include "support/small_terrace.h"

#include "semfield/sim/specimens.h"

namespace semfield::testing {

void SimulateSmallTerrace(const std::filesystem::path& folder, const StagePlanOptions& stage,
                          const std::vector<ViewTilt>& views) {
  SimulationOptions o;
  o.name = "terrace";
  o.specimen_class = SpecimenClass::kTPL;
  o.width = 96;
  o.height = 72;
  o.stage = stage;
  o.views = views;
  o.shadow_rays_per_segment = 16;
  o.se_images = false;
  SpecimenOptions specimen;
  specimen.azimuth_segments = 128;
  Simulate(MakeSpecimen(ProceduralSpecimen::kTerrace, specimen), o, folder);
}

}  // namespace semfield::testing
