#include "semfield/io/output_folder.h"

#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/io/dataset.h"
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

std::string Read(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), {}};
}

void Write(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// A staged run replaces the earlier result only at Commit: one that fails (or is killed)
// before leaves it as it was, and the next run removes the unfinished staging folder.
TEST(OutputFolder, AStagedRunReplacesTheEarlierResultOnlyWhenComplete) {
  testing::TempDir dir;
  {
    OutputFolder folder(dir / "out", "coarse");
    const fs::path staging = folder.StartStaged({"scene.yaml", "camera"}, false);
    Write(staging / "scene.yaml", "old");
    Write(staging / "camera/001.npz", "old");
    EXPECT_FALSE(fs::exists(dir / "out/scene.yaml"));  // not before the commit
    folder.Commit();
  }
  EXPECT_EQ(Read(dir / "out/scene.yaml"), "old");
  EXPECT_EQ(Read(dir / "out/camera/001.npz"), "old");
  try {
    OutputFolder folder(dir / "out", "coarse");
    const fs::path staging = folder.StartStaged({"scene.yaml", "camera", "coarse"}, false);
    Write(staging / "scene.yaml", "new");
    throw InputError("the azimuths are undetermined");  // the run fails halfway
  } catch (const InputError&) {
  }
  EXPECT_EQ(Read(dir / "out/scene.yaml"), "old");
  EXPECT_EQ(Read(dir / "out/camera/001.npz"), "old");
  {
    OutputFolder folder(dir / "out", "coarse");  // the next run removes the staging folder
    EXPECT_FALSE(fs::exists(dir / "out/.semfield.staging"));
    // It may write camera/ and SE/ but writes neither (a dataset without SE images), and
    // replaces the user's SE/.
    Touch(dir / "out/SE/001.png");
    const fs::path staging =
        folder.StartStaged({"scene.yaml", "camera", "SE", "coarse"}, /*overwrite=*/true);
    Write(staging / "scene.yaml", "new");
    Write(staging / "coarse/mesh.ply", "new");
    folder.Commit();
  }
  EXPECT_EQ(Read(dir / "out/scene.yaml"), "new");
  EXPECT_EQ(Read(dir / "out/coarse/mesh.ply"), "new");
  EXPECT_FALSE(fs::exists(dir / "out/camera"));  // the earlier run's, not the new one's
  EXPECT_FALSE(fs::exists(dir / "out/SE"));
  EXPECT_FALSE(fs::exists(dir / "out/.semfield.staging"));
  // What it may write is its own, written or not: a camera/ that appears later (another
  // command's addition) is the next run's to replace, without overwrite.
  Touch(dir / "out/camera/001.npz");
  OutputFolder folder(dir / "out", "coarse");
  EXPECT_NO_THROW(folder.StartStaged({"scene.yaml", "camera"}, false));
}

// A run killed inside Commit, after its result was complete: the next run that takes the
// folder finishes the replacement, whatever command it is, and records it as the killed one's.
TEST(OutputFolder, AReplacementAKillInterruptedIsFinishedByTheNextRun) {
  testing::TempDir dir;
  {
    OutputFolder folder(dir.path(), "import");
    const fs::path staging = folder.StartStaged({"scene.yaml", "Q1", "import_report.json"}, false);
    Write(staging / "scene.yaml", "old");
    Write(staging / "Q1/001.png", "old");
    Write(staging / "import_report.json", "old");
    folder.Commit();
  }
  // As Commit leaves it when killed after moving scene.yaml: the new Q1 still staged.
  Write(dir / ".semfield.staging/Q1/001.png", "new");
  Write(dir / ".semfield.staging/.complete.json",
        R"({"command": "import", "outputs": ["scene.yaml", "Q1"],
            "removed": ["scene.yaml", "Q1", "import_report.json"],
            "recorded": ["scene.yaml", "Q1", "import_report.json"]})");
  Write(dir / "scene.yaml", "new");
  // Until then, readers refuse the half-replaced folder.
  EXPECT_TRUE(HasUnfinishedReplacement(dir.path()));
  EXPECT_NE(ErrorOf([&] { ReadDataset(dir.path()); }).find("stopped halfway"), std::string::npos);
  {
    OutputFolder folder(dir.path(), "coarse");
    EXPECT_EQ(folder.previous_command(), "import");
  }
  EXPECT_EQ(Read(dir / "scene.yaml"), "new");
  EXPECT_EQ(Read(dir / "Q1/001.png"), "new");
  EXPECT_FALSE(fs::exists(dir / "import_report.json"));
  EXPECT_FALSE(fs::exists(dir / ".semfield.staging"));
  EXPECT_NE(Read(dir / "outputs.json").find("\"import\""), std::string::npos);
}

// Inputs and outputs may not be one folder, nor an input inside what the run replaces, nor an
// output inside what another command's next run replaces.
TEST(OutputFolder, ACommandDoesNotWriteOverWhatItReads) {
  testing::TempDir dir;
  fs::create_directories(dir / "result/checkpoint");
  fs::create_directories(dir / "dataset");
  EXPECT_NE(ErrorOf([&] {
              CheckInputOutside(dir / "dataset", dir / "dataset/", {}, "it");
            }).find("is it: write into another folder"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              CheckInputOutside(dir / "result/checkpoint", dir / "result", {"checkpoint"}, "it");
            }).find("would replace its checkpoint"),
            std::string::npos);
  EXPECT_EQ(ErrorOf([&] { CheckInputOutside(dir / "dataset", dir / "other", {}, "it"); }), "");
  EXPECT_NE(ErrorOf([&] {
              CheckOutputOutside(dir / "result/checkpoint/x", dir / "result", {"checkpoint"}, "R");
            }).find("lies inside checkpoint of R"),
            std::string::npos);
  EXPECT_EQ(ErrorOf([&] {
              CheckOutputOutside(dir / "result/extract_64", dir / "result", {"checkpoint"}, "R");
            }),
            "");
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
