#include "semfield/measure/height_profile.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/sim/specimens.h"

namespace semfield {
namespace {

// A strip y ∈ [−1, 1] over the nodes `x`, at heights z(x), facing +z; cells whose left node
// lies in [hole_lo, hole_hi) are left out.
TriangleMesh HeightStrip(const std::vector<double>& x, const std::function<double(double)>& z,
                         double hole_lo = 1e9, double hole_hi = 1e9) {
  TriangleMesh mesh;
  for (const double xi : x) {
    mesh.vertices.emplace_back(xi, -1, z(xi));
    mesh.vertices.emplace_back(xi, 1, z(xi));
  }
  for (int i = 0; i + 1 < static_cast<int>(x.size()); ++i) {
    if (x[i] >= hole_lo && x[i] < hole_hi) continue;
    mesh.triangles.emplace_back(2 * i, 2 * i + 2, 2 * i + 3);
    mesh.triangles.emplace_back(2 * i, 2 * i + 3, 2 * i + 1);
  }
  return mesh;
}

// Four risers of `rise` at x = 3, 6, 9, 12, each 0.04 wide, on a surface of slope `incline`.
double Staircase(double x, double rise, double incline) {
  double z = incline * x;
  for (const double riser : {3.0, 6.0, 9.0, 12.0})
    z += rise * std::clamp((x - riser) / 0.04 + 0.5, 0.0, 1.0);
  return z;
}

std::vector<double> StaircaseNodes() {
  std::vector<double> x;
  for (double v = 0; v <= 15 + 1e-9; v += 0.5) x.push_back(v);
  for (const double riser : {3.0, 6.0, 9.0, 12.0}) {
    x.push_back(riser - 0.02);
    x.push_back(riser + 0.02);
  }
  std::sort(x.begin(), x.end());
  return x;
}

TEST(HeightProfile, ReadsTheTopmostSurfaceAlongTheLine) {
  auto z = [](double x) { return 2 + 0.3 * x; };
  TriangleMesh mesh = HeightStrip({0, 5, 10}, z);
  // An overhang above part of the line: the profile reads its top.
  TriangleMesh roof = HeightStrip({3.95, 6.05}, [](double) { return 20.0; });
  mesh = Joined(mesh, roof);
  const HeightProfile p =
      SampleHeightProfile(mesh, Eigen::Vector2d(1, 0.5), Eigen::Vector2d(9, 0.5), 81);
  ASSERT_EQ(p.s.size(), 81u);
  EXPECT_DOUBLE_EQ(p.Length(), 8.0);
  for (std::size_t i = 0; i < p.s.size(); ++i) {
    EXPECT_NEAR(p.s[i], 0.1 * i, 1e-12);
    const double x = 1 + p.s[i];
    EXPECT_NEAR(p.z[i], x > 3.95 && x < 6.05 ? 20.0 : z(x), 1e-9) << x;
  }
  // Off the mesh: no surface.
  const HeightProfile off =
      SampleHeightProfile(mesh, Eigen::Vector2d(1, 3), Eigen::Vector2d(9, 3), 5);
  for (double h : off.z) EXPECT_TRUE(std::isnan(h));
}

TEST(HeightProfile, StepsOfAStaircaseAreItsRisers) {
  const TriangleMesh mesh =
      HeightStrip(StaircaseNodes(), [](double x) { return Staircase(x, 0.5, 0); });
  const HeightProfile p = SampleHeightProfile(mesh, {0.2, 0}, {14.8, 0}, 1461);
  const std::vector<Step> steps = FindSteps(p);
  ASSERT_EQ(steps.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(steps[k].s + 0.2, 3.0 * (k + 1), 0.03) << k;
    EXPECT_NEAR(steps[k].level_height, 0.5, 1e-9) << k;
    EXPECT_NEAR(steps[k].height_across, 0.5, 1e-9) << k;
    EXPECT_LT(steps[k].from, steps[k].s);
    EXPECT_GT(steps[k].to, steps[k].s);
  }
  // Read the other way, the steps fall.
  const std::vector<Step> down = FindSteps(SampleHeightProfile(mesh, {14.8, 0}, {0.2, 0}, 1461));
  ASSERT_EQ(down.size(), 4u);
  for (const Step& step : down) EXPECT_NEAR(step.level_height, -0.5, 1e-9);
}

TEST(HeightProfile, StepsOnAnInclineAreReadAcrossTheTreads) {
  const double incline = 0.2, rise = 0.4;
  const TriangleMesh mesh =
      HeightStrip(StaircaseNodes(), [&](double x) { return Staircase(x, rise, incline); });
  const std::vector<Step> steps = FindSteps(SampleHeightProfile(mesh, {0.2, 0}, {14.8, 0}, 1461));
  ASSERT_EQ(steps.size(), 4u);
  for (const Step& step : steps) {
    // Tread to tread the stage normal sees the incline too; across the treads, the step.
    EXPECT_NEAR(step.level_height, rise + incline * (step.to - step.from), 1e-6);
    EXPECT_NEAR(step.height_across, rise, 1e-6);
  }
}

TEST(HeightProfile, SlopesAndFineTextureAreNoSteps) {
  std::vector<double> x;
  for (double v = 0; v <= 10 + 1e-9; v += 0.01) x.push_back(v);
  // A ramp carrying a 0.2-wide ripple of 10 nm: finer than the smoothing, no treads.
  const TriangleMesh mesh = HeightStrip(
      x, [](double v) { return 0.5 * v + 0.01 * std::sin(2 * std::acos(-1.0) * v / 0.2); });
  EXPECT_TRUE(FindSteps(SampleHeightProfile(mesh, {0, 0}, {10, 0}, 2001)).empty());
  const TriangleMesh plane = HeightStrip({0, 10}, [](double) { return 1.0; });
  EXPECT_TRUE(FindSteps(SampleHeightProfile(plane, {0, 0}, {10, 0}, 101)).empty());
}

TEST(HeightProfile, NoStepIsReadAcrossAGap) {
  // The riser at x = 6 lies in a hole of the mesh (4.5 ≤ x < 7.5): its two sides are not
  // compared; the others are read.
  const TriangleMesh mesh = HeightStrip(
      StaircaseNodes(), [](double x) { return Staircase(x, 0.5, 0); }, 4.5, 7.5);
  const HeightProfile p = SampleHeightProfile(mesh, {0.2, 0}, {14.8, 0}, 1461);
  EXPECT_TRUE(std::isnan(p.z[600]));
  const std::vector<Step> steps = FindSteps(p);
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_NEAR(steps[0].s + 0.2, 3, 0.03);
  EXPECT_NEAR(steps[1].s + 0.2, 9, 0.03);
  EXPECT_NEAR(steps[2].s + 0.2, 12, 0.03);
}

TEST(HeightProfile, ReadsTheTerracesLayerHeight) {
  // The simulated TPL dome: 0.5 µm layers with rounded edges (no flat treads). Outward from
  // its top layer (a cone in the mesh's tessellation, left out) every layer reads 0.5 µm
  // within 2 %, out to where the layers are 0.7 µm wide.
  SpecimenOptions specimen;
  const TriangleMesh terrace = MakeSpecimen(ProceduralSpecimen::kTerrace, specimen);
  const HeightProfile p = SampleHeightProfile(terrace, {0, 3}, {0, 23}, 4001);
  const std::vector<Step> steps = FindSteps(p);
  EXPECT_EQ(steps.size(), 14u);  // between the 15 treads from r = 6.1 to 22.5 µm
  for (const Step& step : steps) {
    EXPECT_NEAR(step.level_height, -specimen.layer_height_um, 0.02 * specimen.layer_height_um)
        << "at " << step.s << " µm, from " << step.from << " to " << step.to;
  }
}

TEST(HeightProfile, BadInputIsNamed) {
  const TriangleMesh plane = HeightStrip({0, 10}, [](double) { return 1.0; });
  EXPECT_THROW(SampleHeightProfile(TriangleMesh{}, {0, 0}, {1, 0}, 10), InputError);
  EXPECT_THROW(SampleHeightProfile(plane, {1, 0}, {1, 0}, 10), InputError);
  EXPECT_THROW(SampleHeightProfile(plane, {0, 0}, {NAN, 0}, 10), InputError);
  EXPECT_THROW(SampleHeightProfile(plane, {0, 0}, {1, 0}, 1), InputError);
  const HeightProfile p = SampleHeightProfile(plane, {0, 0}, {1, 0}, 10);
  StepOptions options;
  options.smoothing = 0;
  try {
    FindSteps(p, options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("smoothing"), std::string::npos) << e.what();
  }
  options = {};
  options.contrast = 0.5;
  EXPECT_THROW(FindSteps(p, options), InputError);
  options = {};
  options.min_height = NAN;
  EXPECT_THROW(FindSteps(p, options), InputError);
}

}  // namespace
}  // namespace semfield
