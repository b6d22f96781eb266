#include <array>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "sample_dataset.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

struct Result {
  int status;
  std::string output;  // stdout and stderr
};

Result RunSemfield(const std::string& arguments) {
  const std::string command = std::string(SEMFIELD_CLI) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {-1, ""};
  std::string output;
  std::array<char, 4096> buffer;
  while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

TEST(Cli, InfoPrintsTheFactsOfAValidDataset) {
  testing::TempDir dir;
  testing::SampleOptions options;
  Dataset dataset = testing::MakeSampleDataset(options);
  dataset.views[4].segments.clear();
  WriteDataset(dataset, dir.path());
  const Result r = RunSemfield("info " + dir.path().string());
  EXPECT_EQ(r.status, 0) << r.output;
  for (const char* fact : {"views        5 (4 with BSE, 1 depth-only)", "24 x 16 px", "orthographic",
                           "4Q-BSE", "Q1=-65°", "Q4=25°", "10 µm per scene unit", "scene box", "TPL"})
    EXPECT_NE(r.output.find(fact), std::string::npos) << "missing '" << fact << "' in\n" << r.output;
}

TEST(Cli, InfoFailsOnAnInvalidDataset) {
  testing::TempDir dir;
  WriteDataset(testing::MakeSampleDataset(), dir.path());
  std::filesystem::remove(dir / "Q2" / "002.png");
  const Result r = RunSemfield("info " + dir.path().string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("Q2/002.png"), std::string::npos) << r.output;
}

TEST(Cli, PlanPrintsThirtySevenPoses) {
  const Result r = RunSemfield("plan --format csv");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 38);  // header + 37 views
  const Result json = RunSemfield("plan --format json --tilt-step 15");
  ASSERT_EQ(json.status, 0);
  EXPECT_NE(json.output.find("\"tilt_deg\": -45.0"), std::string::npos) << json.output;
  EXPECT_NE(RunSemfield("plan --tilt-step 0").status, 0);
}

}  // namespace
}  // namespace semfield
