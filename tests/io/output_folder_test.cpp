#include "semfield/io/output_folder.h"

#include <fstream>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

void Touch(const fs::path& path) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << "x";
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(OutputFolder, OneRunAtATime) {
  testing::TempDir dir;
  auto first = std::make_unique<OutputFolder>(dir / "out", "reconstruct");
  EXPECT_NE(ErrorOf([&] {
              OutputFolder second(dir / "out", "reconstruct");
            }).find("another semfield run is writing into this folder"),
            std::string::npos);
  first.reset();  // released: the next run gets it
  EXPECT_NO_THROW(OutputFolder(dir / "out", "reconstruct"));
}

TEST(OutputFolder, AFreshRunRemovesWhatTheLastRunRecordedAndNothingElse) {
  testing::TempDir dir;
  {
    OutputFolder folder(dir.path(), "baseline");
    folder.StartFresh({"mesh.ply", "views"}, false);
    Touch(dir / "mesh.ply");
    Touch(dir / "views/001.png");
  }
  Touch(dir / "notes.txt");  // the user's
  {
    OutputFolder folder(dir.path(), "baseline");
    EXPECT_EQ(folder.previous_command(), "baseline");
    folder.StartFresh({"mesh.ply", "baseline.json"}, false);
  }
  EXPECT_FALSE(fs::exists(dir / "mesh.ply"));
  EXPECT_FALSE(fs::exists(dir / "views"));
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
}

TEST(OutputFolder, AnotherCommandsOutputsOrUnrecordedFilesNeedOverwrite) {
  testing::TempDir dir;
  {
    OutputFolder folder(dir.path(), "reconstruct");
    folder.StartFresh({"mesh.ply", "views"}, false);
    Touch(dir / "views/001.png");
  }
  {
    OutputFolder folder(dir.path(), "baseline");
    EXPECT_NE(ErrorOf([&] {
                folder.StartFresh({"mesh.ply"}, false);
              }).find("holds the outputs of `semfield reconstruct`"),
              std::string::npos);
    EXPECT_TRUE(fs::exists(dir / "views/001.png"));  // refused before anything was removed
    folder.StartFresh({"mesh.ply"}, true);
    EXPECT_FALSE(fs::exists(dir / "views"));
  }
  testing::TempDir other;
  Touch(other / "camera/001.npz");  // a dataset semfield did not write
  OutputFolder folder(other.path(), "simulate");
  EXPECT_NE(ErrorOf([&] {
              folder.StartFresh({"camera", "Q1"}, false);
            }).find("no semfield run recorded it"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(other / "camera/001.npz"));
  folder.StartFresh({"camera", "Q1"}, true);
  EXPECT_FALSE(fs::exists(other / "camera"));
}

// Problem 9: temporaries of a killed write were never cleaned up.
TEST(OutputFolder, TakingTheFolderRemovesTheTemporariesOfKilledWrites) {
  testing::TempDir dir;
  Touch(dir / ".mesh.ply.tmp123456");
  Touch(dir / "views/.001.npz.tmp42");
  Touch(dir / "checkpoint.partial/params.bin.tmp");
  Touch(dir / ".notes.tmpfile");  // the user's, not semfield's pattern
  Touch(dir / "mesh.ply");
  OutputFolder folder(dir.path(), "reconstruct");
  EXPECT_FALSE(fs::exists(dir / ".mesh.ply.tmp123456"));
  EXPECT_FALSE(fs::exists(dir / "views/.001.npz.tmp42"));
  EXPECT_FALSE(fs::exists(dir / "checkpoint.partial/params.bin.tmp"));
  EXPECT_TRUE(fs::exists(dir / ".notes.tmpfile"));
  EXPECT_TRUE(fs::exists(dir / "mesh.ply"));
}

TEST(OutputFolder, AManifestPathOutsideTheFolderIsIgnored) {
  testing::TempDir dir;
  Touch(dir / "keep/precious.txt");
  fs::create_directories(dir / "out");
  std::ofstream(dir / "out/outputs.json")
      << R"({"format": "semfield-outputs/1", "command": "baseline", "outputs": ["../keep", "/etc"]})";
  {
    OutputFolder folder(dir / "out", "baseline");
    folder.StartFresh({"mesh.ply"}, false);
  }
  EXPECT_TRUE(fs::exists(dir / "keep/precious.txt"));
  std::ofstream(dir / "out/outputs.json") << "{not json";
  EXPECT_NE(
      ErrorOf([&] { OutputFolder folder(dir / "out", "baseline"); }).find("outputs.json: corrupt"),
      std::string::npos);
}

}  // namespace
}  // namespace semfield
