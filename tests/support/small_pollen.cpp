#include "support/small_pollen.h"

#include "semfield/sim/specimens.h"

namespace semfield::testing {

void SimulateSmallPollen(const std::filesystem::path& folder, const std::vector<ViewTilt>& views) {
  SimulationOptions o;
  o.name = "pollen";
  o.specimen_class = SpecimenClass::kPollen;
  o.width = 96;
  o.height = 72;
  o.views = views;
  o.shadow_rays_per_segment = 64;
  o.se_images = false;
  SpecimenOptions specimen;
  specimen.sphere_subdivisions = 5;
  Simulate(MakeSpecimen(ProceduralSpecimen::kPollen, specimen), o, folder);
}

}  // namespace semfield::testing
