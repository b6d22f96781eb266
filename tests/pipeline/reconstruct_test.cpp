#include "semfield/pipeline/reconstruct.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/io/mesh_io.h"
#include "support/small_terrace.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;
using testing::Slurp;

class ReconstructCall : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    StagePlanOptions stage;
    stage.tilt_min_deg = -15;
    stage.tilt_max_deg = 15;
    stage.tilt_step_deg = 15;
    testing::SimulateSmallTerrace(dir_->path() / "data", stage);
    dataset_ = new Dataset(ReadDataset(dir_->path() / "data"));
  }
  static void TearDownTestSuite() {
    delete dataset_;
    delete dir_;
  }
  static ReconstructionOptions Small() {
    ReconstructionOptions o;
    o.training.steps = 30;
    o.training.bse_start_step = 10;
    o.training.shadow_mask_start_step = 20;
    o.training.field.log2_table_size = 12;
    o.training.rays.target_samples = 8192;
    o.training.occupancy.resolution = 32;
    o.extract.resolution = 64;
    o.log_every = 10;
    o.checkpoint_every = 0;
    o.view_map_stride = 4;
    return o;
  }
  static testing::TempDir* dir_;
  static Dataset* dataset_;
};
testing::TempDir* ReconstructCall::dir_ = nullptr;
Dataset* ReconstructCall::dataset_ = nullptr;

// Reports progress every log_every steps; stops when asked after `stop_after` steps.
class Recorder : public ReconstructionObserver {
 public:
  explicit Recorder(int stop_after = -1) : stop_after_(stop_after) {}
  void OnProgress(const ReconstructionProgress& p) override { reports.push_back(p); }
  bool StopRequested() override { return ++steps_seen_ == stop_after_; }
  std::vector<ReconstructionProgress> reports;

 private:
  int stop_after_;
  int steps_seen_ = 0;
};

TEST_F(ReconstructCall, ReportsProgressAndResumesAStoppedRunToTheSameResult) {
  const fs::path straight = dir_->path() / "straight";
  Recorder recorder;
  const ReconstructionSummary a = Reconstruct(Small(), *dataset_, straight, &recorder);
  EXPECT_EQ(a.termination, ReconstructionSummary::Termination::kFinished);
  EXPECT_EQ(a.end_step, 30);
  EXPECT_GT(a.triangles, 0u);
  EXPECT_EQ(ReadMesh(straight / "mesh.ply").triangles.size(), a.triangles);
  ASSERT_EQ(recorder.reports.size(), 3u);  // steps 10, 20, 30
  EXPECT_EQ(recorder.reports[0].step, 10);
  EXPECT_EQ(recorder.reports[2].step, 30);
  EXPECT_EQ(recorder.reports[2].eta_seconds, 0.0);
  EXPECT_GT(recorder.reports[0].eta_seconds, 0.0);
  EXPECT_GT(recorder.reports[0].samples_per_second, 0.0);
  for (const char* file : {"mesh.obj", "bse_parameters.json", "bse_curves.csv", "loss_history.csv",
                           "views/001.npz", "checkpoint/state.json"})
    EXPECT_TRUE(fs::exists(straight / file)) << file;

  const fs::path resumed = dir_->path() / "resumed";
  Recorder stopper(12);
  const ReconstructionSummary b = Reconstruct(Small(), *dataset_, resumed, &stopper);
  EXPECT_EQ(b.termination, ReconstructionSummary::Termination::kStopped);
  EXPECT_EQ(b.end_step, 12);
  EXPECT_FALSE(fs::exists(resumed / "mesh.ply"));
  EXPECT_TRUE(fs::exists(resumed / "checkpoint/state.json"));
  ReconstructionOptions resume = Small();
  resume.resume = true;
  const ReconstructionSummary c = Reconstruct(resume, *dataset_, resumed);
  EXPECT_EQ(c.start_step, 12);
  EXPECT_EQ(c.end_step, 30);
  EXPECT_EQ(Slurp(resumed / "mesh.ply"), Slurp(straight / "mesh.ply"));
  EXPECT_EQ(Slurp(resumed / "bse_parameters.json"), Slurp(straight / "bse_parameters.json"));
  EXPECT_NE(c.BriefReport().find("final loss"), std::string::npos) << c.BriefReport();
  // Resumed once more from its finished checkpoint: the same outputs again, and no loss
  // reported for steps this run did not take.
  const ReconstructionSummary d = Reconstruct(resume, *dataset_, resumed);
  EXPECT_EQ(d.start_step, 30);
  EXPECT_EQ(d.end_step, 30);
  EXPECT_EQ(Slurp(resumed / "mesh.ply"), Slurp(straight / "mesh.ply"));
  EXPECT_EQ(d.BriefReport().find("final loss"), std::string::npos) << d.BriefReport();
  EXPECT_NE(d.BriefReport().find("none in this run"), std::string::npos) << d.BriefReport();
}

// mesh.ply marks every vertex with its support by the views; extract.keep=supported writes
// only the triangles they support (not the substrate's underside, which none sees).
TEST_F(ReconstructCall, TheMeshSaysWhatTheViewsSupportAndKeepsOnlyThatIfAsked) {
  const fs::path all = dir_->path() / "keep_all";
  const ReconstructionSummary a = Reconstruct(Small(), *dataset_, all);
  std::vector<VertexProperty> properties;
  const TriangleMesh mesh = ReadMesh(all / "mesh.ply", &properties);
  ASSERT_EQ(properties.size(), 4u);
  EXPECT_EQ(properties[0].name, "support");
  EXPECT_EQ(properties[1].name, "incidence_deg");
  EXPECT_EQ(properties[2].name, "supported");
  EXPECT_EQ(properties[3].name, "coarse_offset_um");
  const auto views = static_cast<float>(dataset_->views.size());
  std::size_t supported = 0;
  std::vector<float> offsets;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const float count = properties[0].values[i], incidence = properties[1].values[i];
    ASSERT_TRUE(count >= 0 && count <= views) << count;
    ASSERT_TRUE(incidence == -1 || (incidence >= 0 && incidence < 90)) << incidence;
    if (count > 0) ASSERT_LT(incidence, 60);
    ASSERT_EQ(properties[2].values[i], count >= 1 ? 1.0f : 0.0f);
    supported += count >= 1;
    // The coarse depth's offset is read in the view that sees the vertex best: none without.
    if (incidence == -1) ASSERT_TRUE(std::isnan(properties[3].values[i]));
    if (count >= 1) offsets.push_back(std::abs(properties[3].values[i]));
  }
  // Seen, a vertex has the coarse depth of its pixel (the simulated one covers the views).
  const auto finite =
      std::count_if(offsets.begin(), offsets.end(), [](float o) { return std::isfinite(o); });
  EXPECT_GT(finite, 0.9 * offsets.size());
  EXPECT_GT(supported, mesh.vertices.size() / 4);
  EXPECT_LT(supported, mesh.vertices.size());
  std::vector<VertexProperty> um_properties;
  ReadMesh(all / "mesh_um.ply", &um_properties);
  EXPECT_EQ(um_properties[0].values, properties[0].values);

  ReconstructionOptions o = Small();
  o.keep = SurfaceKeep::kSupported;
  const ReconstructionSummary b = Reconstruct(o, *dataset_, dir_->path() / "keep_supported");
  const TriangleMesh kept = ReadMesh(dir_->path() / "keep_supported" / "mesh.ply", &properties);
  EXPECT_EQ(kept.triangles.size(), b.triangles);
  EXPECT_LT(b.triangles, a.triangles);
  EXPECT_GT(b.triangles, a.triangles / 4);
  for (const Eigen::Vector3i& t : kept.triangles)
    ASSERT_GE(properties[2].values[t[0]] + properties[2].values[t[1]] + properties[2].values[t[2]],
              2.0f);
}

// The depth loss's drift since the BSE term entered is measured over a resumed run as over an
// uninterrupted one (the earlier steps read back from loss_history.csv) and recorded.
TEST_F(ReconstructCall, TheDepthLossDriftSurvivesAResume) {
  ReconstructionOptions o = Small();
  o.training.steps = 420;
  o.training.bse_start_step = 100;
  o.training.shadow_mask_start_step = 150;
  o.log_every = 50;
  const ReconstructionSummary a = Reconstruct(o, *dataset_, dir_->path() / "drift_straight");
  ASSERT_TRUE(a.depth_drift);
  EXPECT_EQ(a.depth_drift->before_step, 99);
  EXPECT_EQ(a.depth_drift->settled_step, 299);
  EXPECT_EQ(a.depth_drift->step, 419);
  EXPECT_GT(a.depth_drift->settled, 0);
  const std::string record = Slurp(dir_->path() / "drift_straight" / "run.json");
  EXPECT_NE(record.find("\"depth_loss\""), std::string::npos) << record;
  EXPECT_NE(record.find("\"settled_step\": 299"), std::string::npos) << record;

  const fs::path resumed = dir_->path() / "drift_resumed";
  Recorder stopper(350);
  EXPECT_EQ(Reconstruct(o, *dataset_, resumed, &stopper).end_step, 350);
  o.resume = true;
  const ReconstructionSummary c = Reconstruct(o, *dataset_, resumed);
  ASSERT_TRUE(c.depth_drift);
  EXPECT_EQ(c.depth_drift->step, 419);
  EXPECT_NEAR(c.depth_drift->settled, a.depth_drift->settled, 1e-5 * a.depth_drift->settled);
  EXPECT_NEAR(c.depth_drift->now, a.depth_drift->now, 1e-5 * a.depth_drift->now);
  EXPECT_EQ(c.depth_drift->Diverging(), a.depth_drift->Diverging());
}

// Range errors name the setting as a user sets it (docs/reconstruction.md), whichever
// options struct holds it.
TEST_F(ReconstructCall, BadSettingsNameTheirKeys) {
  auto expect_key = [&](const std::function<void(ReconstructionOptions&)>& spoil,
                        const std::string& key) {
    ReconstructionOptions o = Small();
    spoil(o);
    try {
      Reconstruct(o, *dataset_, dir_->path() / "never");
      ADD_FAILURE() << key << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("setting '" + key + "'"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir_->path() / "never"));
  };
  expect_key([](auto& o) { o.training.steps = 0; }, "train.steps");
  expect_key([](auto& o) { o.training.field.levels = 0; }, "field.levels");
  expect_key([](auto& o) { o.training.field.learning_rate = -1; }, "field.learning_rate");
  expect_key([](auto& o) { o.training.march.step = 0; }, "render.step");
  expect_key([](auto& o) { o.training.step_pixels = NAN; }, "render.step_pixels");
  expect_key([](auto& o) { o.training.rays.max_rays = 1; }, "render.max_rays");
  expect_key([](auto& o) { o.training.anneal.end_step = -1; }, "render.anneal_end_step");
  expect_key([](auto& o) { o.training.schedule.final_factor = 2; }, "train.lr_final_factor");
  expect_key([](auto& o) { o.training.occupancy.decay = 2; }, "occupancy.decay");
  expect_key([](auto& o) { o.training.scene_box.margin = -1; }, "scene.margin");
  expect_key([](auto& o) { o.training.weights = LossWeights{.depth = -1}; }, "loss.depth");
  expect_key([](auto& o) { o.extract.band = 0; }, "extract.band");
  expect_key([](auto& o) { o.view_map_stride = -1; }, "output.view_map_stride");
}

}  // namespace
}  // namespace semfield
