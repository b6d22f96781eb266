// The workflows' own checks, which the CLI and Python share: settings named when wrong, and
// a run folder of an earlier version left as it is.
#include <fstream>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/workflow/run.h"
#include "semfield/workflow/simulated_acquisition.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SimulatedAcquisition, ViewListsAndUnitsAreParsedOrNamed) {
  const std::vector<ViewTilt> views = ParseViewTilts("none:0,x:-10.5,y:20");
  ASSERT_EQ(views.size(), 3u);
  EXPECT_EQ(views[1].axis, TiltAxis::kX);
  EXPECT_EQ(views[1].tilt_deg, -10.5);
  EXPECT_EQ(views[2].axis, TiltAxis::kY);
  EXPECT_NE(ErrorOf([] { ParseViewTilts("z:10"); }).find("setting 'views'"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseViewTilts("x:ten"); }).find("not a number"), std::string::npos);
  EXPECT_EQ(MicrometresPerUnit("nm"), 1e-3);
  EXPECT_EQ(MicrometresPerUnit("mm"), 1e3);
  EXPECT_NE(ErrorOf([] { MicrometresPerUnit("inch"); }).find("setting 'mesh_unit'"),
            std::string::npos);
}

TEST(SimulatedAcquisition, OneSpecimenAndVendorTiffsOnlyOfASingleAxisStage) {
  SimulatedAcquisitionOptions options;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("exactly one specimen"), std::string::npos);
  options.specimen = ProceduralSpecimen::kTerrace;
  options.mesh = "part.stl";
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("exactly one specimen"), std::string::npos);
  options.mesh.clear();
  options.Check();
  options.tiff = VendorTiffOptions{};
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("single_axis_stage"), std::string::npos);
  options.simulation.stage.single_axis = true;
  options.Check();
  // Explicit views: about x or untilted (a stereo pair, one view), never about y.
  options.simulation.stage.single_axis = false;
  options.simulation.views = ParseViewTilts("x:-5,none:0,x:5");
  options.Check();
  options.simulation.views = ParseViewTilts("x:-5,y:5");
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("explicit views about x"), std::string::npos);
  options.simulation.views.clear();
  options.simulation.stage.single_axis = true;
  options.tiff->bits = 12;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("setting 'tiff_bits'"), std::string::npos);
}

// A run folder of the version before stages.json: starting it afresh would remove its
// checkpoints, so it is refused and left as it is.
TEST(Run, AnEarlierVersionsRunFolderIsLeftAsItIs) {
  testing::TempDir dir;
  fs::create_directories(dir / "files");
  const fs::path out = dir / "out";
  fs::create_directories(out / "reconstruction" / "checkpoint");
  std::ofstream(out / "run.json") << R"({"format": "semfield-run/1", "stages": {}})";
  std::ofstream(out / "outputs.json") << R"({"format": "semfield-outputs/1", "command": "run",
             "outputs": ["run.json", "import", "dataset", "reconstruction"]})";
  const std::string error = ErrorOf([&] { semfield::Run(dir / "files", out, {}); });
  EXPECT_NE(error.find("run.json: is the record of a run by an earlier version"), std::string::npos)
      << error;
  EXPECT_NE(error.find("overwrite"), std::string::npos) << error;
  EXPECT_TRUE(fs::is_directory(out / "reconstruction" / "checkpoint"));
  // Other files in the folder of files are inputs too: refused before anything is written.
  RunOptions options;
  options.config = dir / "missing.yaml";
  EXPECT_NE(
      ErrorOf([&] { semfield::Run(dir / "files", dir / "other", options); }).find("missing.yaml"),
      std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "other"));
}

}  // namespace
}  // namespace semfield
