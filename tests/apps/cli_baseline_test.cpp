// `semfield baseline tsdf|photometric` on a tiny simulated dataset, scored by `semfield eval`.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include "run_semfield.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

using testing::RunSemfield;

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

class CliBaseline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const testing::CliResult r =
        testing::SimulateTinyTerrace(Data(), "--views none:0,x:-20,x:20,y:-20,y:20");
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Data() { return (dir_->path() / "data").string(); }
  static testing::TempDir* dir_;
};
testing::TempDir* CliBaseline::dir_ = nullptr;

TEST_F(CliBaseline, BothBaselinesWriteAResultThatEvalScores) {
  for (const std::string method : {"tsdf", "photometric"}) {
    const fs::path out = dir_->path() / method;
    const testing::CliResult run =
        RunSemfield("baseline " + method + " " + Data() + " -o " + out.string());
    ASSERT_EQ(run.status, 0) << run.output;
    for (const char* file : {"mesh.ply", "mesh_um.ply", "baseline.json"})
      EXPECT_TRUE(fs::exists(out / file)) << method << ": " << file;
    const nlohmann::json report = ReadJson(out / "baseline.json");
    EXPECT_EQ(report["method"], method);
    EXPECT_GT(report["mesh"]["triangles"].get<int>(), 100);
    EXPECT_GT(report["seconds"]["total"].get<double>(), 0);
    if (method == "photometric") {
      EXPECT_EQ(report["view"], 1);  // the untilted view
    }

    const testing::CliResult eval =
        RunSemfield("eval " + out.string() + " --truth " + Data() + " --samples 20000");
    ASSERT_EQ(eval.status, 0) << eval.output;
    ASSERT_TRUE(fs::exists(out / "metrics.json"));
    const nlohmann::json metrics = ReadJson(out / "metrics.json");
    EXPECT_GT(metrics["reconstruction"]["chamfer"].get<double>(), 0);
    EXPECT_TRUE(metrics["E_BSE"].is_null());
    EXPECT_TRUE(metrics["S_shadow"].is_null());
    EXPECT_NE(eval.output.find("E_BSE n/a, S_shadow n/a"), std::string::npos) << eval.output;
  }
  // A region of interest given in µm (here: above the substrate) is the one scored.
  const fs::path tsdf = dir_->path() / "tsdf";
  const std::string eval = "eval " + tsdf.string() + " --truth " + Data() + " --samples 20000";
  ASSERT_EQ(
      RunSemfield(eval + " --roi -100 -100 0.3 100 100 100 -o " + (tsdf / "roi.json").string())
          .status,
      0);
  const nlohmann::json roi = ReadJson(tsdf / "roi.json");
  const auto lo = roi["definitions"]["region_of_interest_scene_units"]["lo"];
  EXPECT_GT(lo[2].get<double>(), 0.0);
  const testing::CliResult bad = RunSemfield(eval + " --roi 1 1 1 0 0 0");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--roi"), std::string::npos) << bad.output;
}

TEST_F(CliBaseline, BadSettingsAndDatasetsAreClearErrors) {
  const std::string out = (dir_->path() / "bad").string();
  auto expect_error = [&](const std::string& args, const std::string& mention) {
    const testing::CliResult r = RunSemfield(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(mention), std::string::npos) << args << "\n" << r.output;
  };
  expect_error("baseline tsdf " + Data() + " -o " + out + " --voxel-size -1", "tsdf.voxel_size");
  expect_error("baseline tsdf " + Data() + " -o " + out + " --truncation 0", "tsdf.truncation");
  expect_error("baseline photometric " + Data() + " -o " + out + " --view 6", "photometric.view");
  expect_error("baseline photometric " + Data() + " -o " + out + " --min-signal 1.5",
               "photometric.min_signal");
  expect_error("baseline tsdf " + (dir_->path() / "nowhere").string() + " -o " + out,
               "does not exist");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace semfield
