// The batch's table (ReadBatchTable): columns, relative paths, what goes to `semfield run` and
// what to the reconstruction, and a folder of folders. The batch itself runs in tests/batch.
#include "semfield/workflow/batch.h"

#include <fstream>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

TEST(BatchTable, ReadsColumnsInAnyOrderWithPathsFromTheTablesFolder) {
  testing::TempDir dir;
  fs::create_directories(dir / "tables");
  fs::create_directories(dir / "raw" / "p1");
  fs::create_directories(dir / "raw" / "p2");
  fs::create_directories(dir / "sim" / "truth");
  // A spreadsheet's byte-order mark, a comment, a blank line, cells with spaces around them.
  std::ofstream(dir / "tables" / "t.csv")
      << "\xEF\xBB\xBF"
      << "Files, specimen ,truth,settings\n"
      << "# particles of batch 7\n\n"
      << "../raw/p1, p1 ,../sim, --detector=4Q train.steps=40   extract.resolution=96 "
         "--views=v.csv\n"
      << (dir / "raw" / "p2").string() << ",p2,,\n";
  const std::vector<BatchSpecimen> specimens = ReadBatchTable(dir / "tables" / "t.csv");
  ASSERT_EQ(specimens.size(), 2u);
  EXPECT_EQ(specimens[0].name, "p1");
  EXPECT_EQ(specimens[0].files, fs::absolute(dir / "raw" / "p1").lexically_normal());
  EXPECT_EQ(specimens[0].truth, fs::absolute(dir / "sim").lexically_normal());
  // A file an option names is found from the table's folder, as the files are.
  EXPECT_EQ(specimens[0].options,
            (std::vector<std::string>{
                "--detector=4Q",
                "--views=" + fs::absolute(dir / "tables" / "v.csv").lexically_normal().string()}));
  EXPECT_EQ(specimens[0].settings,
            (std::vector<std::string>{"train.steps=40", "extract.resolution=96"}));
  EXPECT_EQ(specimens[1].name, "p2");
  EXPECT_TRUE(specimens[1].truth.empty());
  EXPECT_TRUE(specimens[1].settings.empty() && specimens[1].options.empty());
}

TEST(BatchTable, RefusesWhatNoJobCouldRunNamingTheLine) {
  testing::TempDir dir;
  fs::create_directories(dir / "raw");
  auto refusal = [&](const std::string& text) {
    std::ofstream(dir / "t.csv") << text;
    try {
      ReadBatchTable(dir / "t.csv");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(
      refusal("specimen,files\nx,raw\nx,raw\n").find("t.csv:3: the specimen 'x' appears twice"),
      std::string::npos);
  EXPECT_NE(refusal("specimen\nx\n").find("must name the columns specimen and files"),
            std::string::npos);
  EXPECT_NE(refusal("specimen,files\nx,raw,extra\n").find("3 cells, the header has 2"),
            std::string::npos);
  EXPECT_NE(refusal("specimen,files,settings\nx,raw,-q\n").find("no `semfield run` option"),
            std::string::npos);
  EXPECT_NE(refusal("specimen,files,settings\nx,raw,--overwrite\n").find("the batch's to set"),
            std::string::npos);
  EXPECT_NE(refusal("specimen,files,settings\nx,raw,render.target_samples=0\n")
                .find("render.target_samples"),
            std::string::npos);
  EXPECT_NE(refusal("specimen,files,truth\nx,raw,raw\n").find("not a simulated dataset"),
            std::string::npos);
  EXPECT_NE(refusal("specimen,files\n.hidden,raw\n").find("must be letters"), std::string::npos);
  EXPECT_NE(refusal("specimen,files\nworkflow,raw\n").find("the batch's own folder name"),
            std::string::npos);
}

TEST(BatchTable, AFolderOfFoldersIsOneSpecimenPerFolderInNameOrder) {
  testing::TempDir dir;
  for (const char* name : {"b_2", "a.1", ".snapshots"}) fs::create_directories(dir / "d" / name);
  std::ofstream(dir / "d" / "notes.txt") << "not a specimen";
  const std::vector<BatchSpecimen> specimens = ReadBatchTable(dir / "d");
  ASSERT_EQ(specimens.size(), 2u);
  EXPECT_EQ(specimens[0].name, "a.1");
  EXPECT_EQ(specimens[1].name, "b_2");
  EXPECT_EQ(specimens[1].files, fs::absolute(dir / "d" / "b_2").lexically_normal());
  fs::create_directories(dir / "empty");
  EXPECT_THROW(ReadBatchTable(dir / "empty"), InputError);
  EXPECT_THROW(ReadBatchTable(dir / "missing.csv"), InputError);
}

}  // namespace
}  // namespace semfield
