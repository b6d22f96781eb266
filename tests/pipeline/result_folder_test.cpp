// ResultFolder: the one way to open a result, and the checkpoints it keeps.
#include "semfield/pipeline/result_folder.h"

#include <fstream>

#include <gtest/gtest.h>

#include "sample_dataset.h"
#include "semfield/core/error.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

std::string OpenError(const fs::path& path) {
  try {
    ResultFolder::Open(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

TEST(ResultFolder, OpensAResultOfAnUnchangedDatasetAndRefusesEveryOtherWithTheFileNamed) {
  testing::TempDir dir;
  const fs::path data = dir / "data", result = dir / "result";
  WriteDataset(testing::MakeSampleDataset(), data);
  ResultFolder(result).WriteDatasetRecord(ReadDataset(data));
  const ResultFolder opened = ResultFolder::Open(result);
  EXPECT_EQ(opened.dataset().views.size(), 5u);
  EXPECT_EQ(opened.ReadDatasetRecord().dataset, fs::absolute(data));

  EXPECT_NE(OpenError(dir / "nothing").find("is not a folder"), std::string::npos);
  EXPECT_NE(OpenError(data).find("dataset.json: not found: not a result folder"),
            std::string::npos);
  // The dataset changed: one view's image.
  Dataset changed = ReadDataset(data);
  changed.views[0].segments[0](3, 4) ^= 0x40;
  WriteDataset(changed, data);
  EXPECT_NE(OpenError(result).find("dataset.json: was made from " + fs::absolute(data).string() +
                                   ", which has changed since: view 001 differs"),
            std::string::npos)
      << OpenError(result);
  // Gone, or no longer a dataset.
  fs::rename(data, dir / "moved");
  EXPECT_NE(OpenError(result).find("which is gone"), std::string::npos) << OpenError(result);
  fs::create_directories(data);
  EXPECT_NE(OpenError(result).find("which no longer reads"), std::string::npos)
      << OpenError(result);
  WriteText(result / "dataset.json", "{\"dataset\": 3}");
  EXPECT_NE(OpenError(result).find("dataset.json: corrupt"), std::string::npos)
      << OpenError(result);
  // A folder opened for writing only has no dataset.
  EXPECT_THROW(ResultFolder(result).dataset(), std::logic_error);
}

TEST(ResultFolder, CheckpointsAreTheCompleteOnesNewestFirst) {
  testing::TempDir dir;
  const ResultFolder result(dir.path());
  EXPECT_FALSE(result.HasCheckpoint());
  auto state = [&](const std::string& name, int step) {
    WriteText(dir / name / "state.json",
              "{\"format\": \"semfield-checkpoint/3\", \"step\": " + std::to_string(step) + "}");
  };
  fs::create_directories(dir / "checkpoint.partial");  // a write killed before its state.json
  EXPECT_TRUE(result.HasCheckpoint());
  EXPECT_FALSE(result.HasResumableCheckpoint());
  state("checkpoint", 10);
  state("checkpoint.previous", 20);  // killed between the renames: the previous is newer
  EXPECT_EQ(result.CheckpointsNewestFirst(),
            (std::vector<fs::path>{dir / "checkpoint.previous", dir / "checkpoint"}));
  WriteText(dir / "checkpoint" / "state.json", "{\"format\": \"semfield-checkpoint/2\"}");
  EXPECT_EQ(result.CheckpointsNewestFirst(), (std::vector<fs::path>{dir / "checkpoint.previous"}));
}

TEST(ResultFolder, NamesEveryFileOnceAndKnowsWhatIsInside) {
  const ResultFolder result("/r");
  EXPECT_EQ(result.view_maps(7), fs::path("/r/views/007.npz"));
  EXPECT_EQ(result.extraction(1024), fs::path("/r/extract_1024"));
  EXPECT_EQ(ResultFolder::MeshFiles(false), (std::vector<std::string>{"mesh.ply", "mesh.obj"}));
  const std::vector<std::string> outputs = ResultFolder::ReconstructionOutputs();
  for (const char* name : {"config.yaml", "loss_history.csv", "run.json", "dataset.json",
                           "checkpoint", "checkpoint.partial", "checkpoint.previous", "views",
                           "mesh_um.stl", "metrics.json", "report"})
    EXPECT_NE(std::find(outputs.begin(), outputs.end(), name), outputs.end()) << name;
  for (const std::string& name : ResultFolder::BaselineOutputs())
    EXPECT_EQ(name.find("checkpoint"), std::string::npos) << name;
  EXPECT_TRUE(ResultFolder::IsInside("mesh.ply"));
  EXPECT_TRUE(ResultFolder::IsInside("extract_1024/mesh.ply"));
  EXPECT_TRUE(ResultFolder::IsInside("a/../mesh.ply"));
  EXPECT_FALSE(ResultFolder::IsInside(""));
  EXPECT_FALSE(ResultFolder::IsInside("/etc/passwd"));
  EXPECT_FALSE(ResultFolder::IsInside("../other/mesh.ply"));
  EXPECT_FALSE(ResultFolder::IsInside("a/../../mesh.ply"));
}

}  // namespace
}  // namespace semfield
