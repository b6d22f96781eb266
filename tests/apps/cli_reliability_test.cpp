// The output-folder contract and checkpoints as one unit (docs/reliability.md), as a user
// meets them: reused folders, kills at random moments, SIGTERM.
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "run_semfield.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;
using testing::RunSemfield;
using testing::Slurp;
using testing::Spawn;
using testing::WaitForLog;

// The step of the newest complete checkpoint in `out` (−1: none).
int CheckpointStep(const fs::path& out) {
  int newest = -1;
  for (const char* name : {"checkpoint", "checkpoint.partial", "checkpoint.previous"}) {
    const std::string state = Slurp(out / name / "state.json");
    const std::size_t at = state.find("\"step\": ");
    if (at != std::string::npos) newest = std::max(newest, std::stoi(state.substr(at + 8)));
  }
  return newest;
}

class CliReliability : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const testing::CliResult r =
        testing::SimulateTinyTerrace(Data(), "--tilt-min -15 --tilt-max 15 --tilt-step 15");
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Data() { return (dir_->path() / "data").string(); }
  static std::string Reconstruct(const fs::path& out, const std::string& more = "") {
    return "reconstruct " + Data() + " -o " + out.string() +
           " train.steps=40 train.bse_start_step=10 train.shadow_mask_start_step=20"
           " field.log2_table_size=12 render.target_samples=8192 occupancy.resolution=32"
           " extract.resolution=64 train.log_every=5 output.view_map_stride=4 " +
           more;
  }
  static testing::TempDir* dir_;
};
testing::TempDir* CliReliability::dir_ = nullptr;

// A second run into a folder that holds a checkpoint must not silently replace it: it is
// refused, and the checkpoint is untouched.
TEST_F(CliReliability, AFreshRunDoesNotReplaceAnEarlierRunsCheckpoint) {
  const fs::path out = dir_->path() / "rerun";
  ASSERT_EQ(RunSemfield(Reconstruct(out)).status, 0);
  const std::string state = Slurp(out / "checkpoint/state.json");
  const testing::CliResult again = RunSemfield(Reconstruct(out, "train.steps=8"));
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_NE(again.output.find("continue it with resume"), std::string::npos) << again.output;
  EXPECT_EQ(Slurp(out / "checkpoint/state.json"), state);
  const testing::CliResult overwrite = RunSemfield(Reconstruct(out, "train.steps=8 --overwrite"));
  ASSERT_EQ(overwrite.status, 0) << overwrite.output;
  EXPECT_NE(Slurp(out / "checkpoint/state.json"), state);
}

// --resume checks the dataset and the settings, and a failed resume must not rewrite
// config.yaml: every difference is listed and nothing is written.
TEST_F(CliReliability, AResumeMustMatchTheDatasetAndTheSettings) {
  const fs::path out = dir_->path() / "resume_check";
  ASSERT_EQ(RunSemfield(Reconstruct(out, "train.steps=10")).status, 0);
  const std::string config = Slurp(out / "config.yaml");
  const fs::path other = dir_->path() / "other_data";
  ASSERT_EQ(
      testing::SimulateTinyTerrace(other.string(), "--views none:0,x:-20,x:20,y:-20,y:20").status,
      0);
  const testing::CliResult wrong_data =
      RunSemfield("reconstruct " + other.string() + " -o " + out.string() +
                  " train.steps=10 train.bse_start_step=10 train.shadow_mask_start_step=20"
                  " field.log2_table_size=12 render.target_samples=8192 occupancy.resolution=32"
                  " extract.resolution=64 --resume");
  EXPECT_EQ(wrong_data.status, 2) << wrong_data.output;
  EXPECT_NE(wrong_data.output.find("the dataset: "), std::string::npos) << wrong_data.output;
  EXPECT_NE(wrong_data.output.find("differ"), std::string::npos) << wrong_data.output;
  const testing::CliResult wrong_settings =
      RunSemfield(Reconstruct(out, "train.steps=10 loss.bse=0 field.hidden=32 --resume"));
  EXPECT_EQ(wrong_settings.status, 2) << wrong_settings.output;
  EXPECT_NE(wrong_settings.output.find("loss.bse 1 in the checkpoint, 0 now"), std::string::npos)
      << wrong_settings.output;
  EXPECT_NE(wrong_settings.output.find("field.hidden 64 in the checkpoint, 32 now"),
            std::string::npos)
      << wrong_settings.output;
  const testing::CliResult fewer = RunSemfield(Reconstruct(out, "train.steps=5 --resume"));
  EXPECT_EQ(fewer.status, 2) << fewer.output;
  EXPECT_NE(fewer.output.find("below the 10 steps done"), std::string::npos) << fewer.output;
  EXPECT_EQ(Slurp(out / "config.yaml"), config);  // no failed resume rewrote it
  // Output-only settings may change, and train.steps may grow.
  const testing::CliResult longer =
      RunSemfield(Reconstruct(out, "train.steps=20 train.log_every=2 field.threads=1 --resume"));
  EXPECT_EQ(longer.status, 0) << longer.output;
  EXPECT_NE(longer.output.find("at step 10"), std::string::npos) << longer.output;

  // eval must not score a result against any truth: it must be the result's dataset.
  const testing::CliResult foreign =
      RunSemfield("eval " + out.string() + " --truth " + other.string());
  EXPECT_EQ(foreign.status, 2) << foreign.output;
  EXPECT_NE(foreign.output.find("was made from"), std::string::npos) << foreign.output;
  EXPECT_NE(foreign.output.find(other.string()), std::string::npos) << foreign.output;
  EXPECT_FALSE(fs::exists(out / "metrics.json"));
  // Its own dataset passes that check (this result's quarter-size view maps fail a later one).
  const testing::CliResult own = RunSemfield("eval " + out.string() + " --truth " + Data());
  EXPECT_EQ(own.output.find("was made from"), std::string::npos) << own.output;
}

// A baseline written over a reconstruction's folder must not keep its views and Φ̂, which
// `eval` would then score as the baseline's.
TEST_F(CliReliability, ABaselineDoesNotMixWithAReconstructionsOutputs) {
  const fs::path out = dir_->path() / "mixed";
  ASSERT_EQ(RunSemfield(Reconstruct(out)).status, 0);
  const std::string tsdf = "baseline tsdf " + Data() + " -o " + out.string();
  const testing::CliResult refused = RunSemfield(tsdf);
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("semfield reconstruct"), std::string::npos) << refused.output;
  EXPECT_TRUE(fs::exists(out / "views/001.npz"));
  const testing::CliResult replaced = RunSemfield(tsdf + " --overwrite");
  ASSERT_EQ(replaced.status, 0) << replaced.output;
  for (const char* stale : {"views", "bse_parameters.json", "checkpoint", "report", "run.json"})
    EXPECT_FALSE(fs::exists(out / stale)) << stale;
  for (const char* own : {"baseline.json", "mesh.obj", "mesh_um.stl"})
    EXPECT_TRUE(fs::exists(out / own)) << own;
}

// The same for simulate: re-simulating into a dataset folder must not leave a mixed dataset.
TEST_F(CliReliability, SimulatingAgainReplacesTheWholeDataset) {
  const fs::path out = dir_->path() / "resimulated";
  ASSERT_EQ(testing::SimulateTinyTerrace(out.string(), "--views none:0,x:-20,x:20").status, 0);
  ASSERT_EQ(testing::SimulateTinyTerrace(out.string(), "--views none:0,y:10").status, 0);
  int cameras = 0;
  for (const auto& entry : fs::directory_iterator(out / "camera"))
    cameras += entry.is_regular_file();
  EXPECT_EQ(cameras, 2);
  EXPECT_EQ(RunSemfield("info " + out.string()).status, 0);
}

// Problems 5 and 7: one run at a time per folder; SIGTERM (a scheduler's time limit) stops
// with a checkpoint like Ctrl-C.
TEST_F(CliReliability, ASecondRunWaitsItsTurnAndSigtermLeavesACheckpoint) {
  const fs::path out = dir_->path() / "busy", log = dir_->path() / "busy.log";
  const pid_t pid = Spawn(Reconstruct(out, "train.steps=100000 train.checkpoint_every=0"), log);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitForLog(log, "step    10/")) << Slurp(log);
  const testing::CliResult second = RunSemfield(Reconstruct(out, "--resume"));
  EXPECT_EQ(second.status, 2) << second.output;
  EXPECT_NE(second.output.find("another semfield run"), std::string::npos) << second.output;
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM) << Slurp(log);
  EXPECT_NE(Slurp(log).find("continue with --resume"), std::string::npos) << Slurp(log);
  EXPECT_TRUE(fs::exists(out / "checkpoint/state.json"));
}

// Fault injection: a run killed with SIGKILL at random moments — inside training steps and
// their checkpoint writes (one every step), in extraction and view maps — and resumed each
// time ends with the same mesh and Φ̂ as a run left alone.
TEST_F(CliReliability, KilledAtRandomAndResumedEqualsUninterrupted) {
  // Progress every step, so that a kill can be aimed at any step.
  const std::string settings = "train.checkpoint_every=1 train.log_every=1";
  const fs::path straight = dir_->path() / "alone";
  const auto start = std::chrono::steady_clock::now();
  const testing::CliResult alone = RunSemfield(Reconstruct(straight, settings));
  ASSERT_EQ(alone.status, 0) << alone.output;
  const double run_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  const fs::path out = dir_->path() / "killed", log = dir_->path() / "killed.log";
  std::mt19937 rng(2026);
  int kills = 0, attempts = 0;
  std::string reached;  // the newest checkpoint's step after each kill
  while (kills < 24 && ++attempts < 200) {
    const int step = CheckpointStep(out);
    const pid_t pid =
        Spawn(Reconstruct(out, settings + (step >= 0 ? " --resume" : " --overwrite")), log);
    ASSERT_GT(pid, 0);
    if (step < 40) {
      // Somewhere in one of the next few steps: its compute or its checkpoint write.
      const int target = std::uniform_int_distribution<int>(step + 1, std::min(step + 6, 40))(rng);
      char line[32];
      std::snprintf(line, sizeof line, "step %5d/40", target);
      WaitForLog(log, line);
      std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(
          std::uniform_real_distribution<double>(0, run_ms / 40)(rng)));
    } else {
      // Trained: in the final checkpoint, the extraction or the view maps.
      WaitForLog(log, "segments; scene box");
      std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(
          std::uniform_real_distribution<double>(0, run_ms / 3)(rng)));
    }
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFSIGNALED(status)) {
      ++kills;
      reached += " " + std::to_string(CheckpointStep(out));
      continue;
    }
    // Finished before the kill: it must have succeeded.
    ASSERT_TRUE(WIFEXITED(status));
    ASSERT_EQ(WEXITSTATUS(status), 0) << Slurp(log);
  }
  EXPECT_GE(kills, 20) << attempts << " attempts";
  const testing::CliResult last = RunSemfield(
      Reconstruct(out, settings + (CheckpointStep(out) >= 0 ? " --resume" : " --overwrite")));
  ASSERT_EQ(last.status, 0) << last.output;
  EXPECT_TRUE(Slurp(out / "mesh.ply") == Slurp(straight / "mesh.ply"));
  EXPECT_EQ(Slurp(out / "bse_parameters.json"), Slurp(straight / "bse_parameters.json"));
  std::printf("%d kills in %d attempts (run of %.0f ms alone); checkpoint step after each:%s\n",
              kills, attempts, run_ms, reached.c_str());
}

// Every command that reads a result opens it one way (ResultFolder::Open): once the dataset
// it was made from has changed, extract, report, heightmap, profile and eval refuse it with
// the same words, and write nothing.
TEST_F(CliReliability, AResultWhoseDatasetChangedIsRefusedByEveryReader) {
  const fs::path data = dir_->path() / "changing";
  fs::copy(Data(), data, fs::copy_options::recursive);
  const fs::path out = dir_->path() / "of_changing", tsdf = dir_->path() / "tsdf_of_changing";
  ASSERT_EQ(RunSemfield("reconstruct " + data.string() + " -o " + out.string() +
                        " train.steps=10 train.bse_start_step=5 train.shadow_mask_start_step=8"
                        " field.log2_table_size=12 render.target_samples=8192"
                        " occupancy.resolution=32 extract.resolution=64 output.view_map_stride=4")
                .status,
            0);
  ASSERT_EQ(RunSemfield("baseline tsdf " + data.string() + " -o " + tsdf.string()).status, 0);
  // Both are readable while the dataset is as it was.
  ASSERT_EQ(RunSemfield("heightmap " + out.string()).status, 0);
  ASSERT_EQ(RunSemfield("heightmap " + tsdf.string()).status, 0);
  fs::copy_file(data / "Q1" / "002.png", data / "Q1" / "001.png",
                fs::copy_options::overwrite_existing);
  const std::string profile = " --from -10 0 --to 10 0";
  for (const std::string& command :
       {"extract " + out.string() + " --resolution 32", "report " + out.string(),
        "heightmap " + out.string() + " -o " + (dir_->path() / "maps").string(),
        "profile " + out.string() + profile, "eval " + out.string() + " --truth " + data.string(),
        "report " + tsdf.string(), "profile " + tsdf.string() + profile,
        "eval " + tsdf.string() + " --truth " + data.string()}) {
    const testing::CliResult r = RunSemfield(command);
    EXPECT_EQ(r.status, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find("dataset.json: was made from " + fs::absolute(data).string() +
                            ", which has changed since: view 001 differs"),
              std::string::npos)
        << command << "\n"
        << r.output;
  }
  EXPECT_FALSE(fs::exists(out / "extract_32"));
  EXPECT_FALSE(fs::exists(dir_->path() / "maps"));
  EXPECT_FALSE(fs::exists(out / "profiles"));
  EXPECT_FALSE(fs::exists(out / "metrics.json"));
}

}  // namespace
}  // namespace semfield
