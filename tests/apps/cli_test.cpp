#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include "run_semfield.h"
#include "sample_dataset.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/npz.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

using testing::RunSemfield;

TEST(Cli, InfoPrintsTheFactsOfAValidDataset) {
  testing::TempDir dir;
  testing::SampleOptions options;
  Dataset dataset = testing::MakeSampleDataset(options);
  dataset.views[4].segments.clear();
  WriteDataset(dataset, dir.path());
  const testing::CliResult r = RunSemfield("info " + dir.path().string());
  EXPECT_EQ(r.status, 0) << r.output;
  for (const char* fact :
       {"views        5 (4 with BSE, 1 depth-only)", "24 x 16 px", "orthographic", "4Q-BSE",
        "Q1=-65°", "Q4=25°", "10 µm per scene unit", "scene box", "TPL"})
    EXPECT_NE(r.output.find(fact), std::string::npos) << "missing '" << fact << "' in\n"
                                                      << r.output;
}

TEST(Cli, InfoFailsOnAnInvalidDataset) {
  testing::TempDir dir;
  WriteDataset(testing::MakeSampleDataset(), dir.path());
  std::filesystem::remove(dir / "Q2" / "002.png");
  const testing::CliResult r = RunSemfield("info " + dir.path().string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("Q2/002.png"), std::string::npos) << r.output;
}

// Command-line mistakes and paths the OS refuses (a symlink loop) exit 2 with the reason,
// not with some other code or as internal errors (exit 3).
TEST(Cli, UsageAndFilesystemErrorsExitTwoWithTheReason) {
  const testing::CliResult unknown = RunSemfield("plan --no-such-flag");
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  const testing::CliResult missing = RunSemfield("reconstruct");
  EXPECT_EQ(missing.status, 2) << missing.output;
  EXPECT_EQ(RunSemfield("--help").status, 0);
  testing::TempDir dir;
  std::filesystem::create_symlink(dir / "loop", dir / "loop");
  const testing::CliResult loop = RunSemfield("info " + (dir / "loop").string());
  EXPECT_EQ(loop.status, 2) << loop.output;
  EXPECT_NE(loop.output.find("loop"), std::string::npos) << loop.output;
  EXPECT_EQ(loop.output.find("internal error"), std::string::npos) << loop.output;
}

// The acquisition as a microscope hands it over (simulated FEI TIFFs of a 3Q detector, on a
// single-axis stage), imported and inspected from the command line; reconstruct then says
// that coarse geometry is missing.
TEST(Cli, ImportThenInfoOnSimulatedVendorTiffs) {
  testing::TempDir dir;
  const testing::CliResult sim = RunSemfield(
      "simulate --specimen terrace --size 48 36 --tilt-min -15 --tilt-max 15 --tilt-step 15 "
      "--shadow-rays 4 --detector 3Q --single-axis-stage --tiff fei -o " +
      (dir / "sim").string());
  ASSERT_EQ(sim.status, 0) << sim.output;
  const testing::CliResult imported =
      RunSemfield("import " + (dir / "sim" / "tiff").string() + " -o " + (dir / "data").string());
  ASSERT_EQ(imported.status, 0) << imported.output;
  EXPECT_NE(imported.output.find("5 views of 48x36 px"), std::string::npos) << imported.output;
  const testing::CliResult info = RunSemfield("info " + (dir / "data").string());
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("3Q-BSE"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("no view has coarse depth (cameras only)"), std::string::npos)
      << info.output;
  const testing::CliResult rec = RunSemfield("reconstruct " + (dir / "data").string() + " -o " +
                                             (dir / "rec").string() + " train.steps=2");
  EXPECT_EQ(rec.status, 2) << rec.output;
  EXPECT_NE(rec.output.find("coarse"), std::string::npos) << rec.output;
  // A folder of files without metadata: the error names the file and the field.
  std::filesystem::create_directories(dir / "bare");
  std::ofstream(dir / "bare" / "x.tif") << "not a tiff";
  const testing::CliResult bare =
      RunSemfield("import " + (dir / "bare").string() + " -o " + (dir / "bare_out").string());
  EXPECT_EQ(bare.status, 2) << bare.output;
  EXPECT_NE(bare.output.find("x.tif: is not a TIFF, PNG, JPEG or BMP image"), std::string::npos)
      << bare.output;
}

// TIFFs plus a coarse mesh in the dataset's frame (the simulator's coarse geometry, moved so
// that the eucentric point is the origin): the imported dataset has depth in every view and
// reconstructs.
TEST(Cli, ImportWithACoarseMeshReconstructs) {
  testing::TempDir dir;
  const testing::CliResult sim = RunSemfield(
      "simulate --specimen terrace --size 48 36 --tilt-min -15 --tilt-max 15 --tilt-step 15 "
      "--shadow-rays 4 --no-se --single-axis-stage --tiff zeiss -o " +
      (dir / "sim").string());
  ASSERT_EQ(sim.status, 0) << sim.output;
  const nlohmann::json simulation =
      nlohmann::json::parse(testing::Slurp(dir / "sim" / "truth" / "simulation.json"));
  const Eigen::Vector3d centre(simulation["rotation_centre"][0], simulation["rotation_centre"][1],
                               simulation["rotation_centre"][2]);
  TriangleMesh coarse = ReadMesh(dir / "sim" / "truth" / "coarse_mesh.ply");
  for (Eigen::Vector3d& v : coarse.vertices) v -= centre;
  WriteMesh(dir / "coarse.ply", coarse);
  const testing::CliResult imported =
      RunSemfield("import " + (dir / "sim" / "tiff").string() + " -o " + (dir / "data").string() +
                  " --coarse-mesh " + (dir / "coarse.ply").string());
  ASSERT_EQ(imported.status, 0) << imported.output;
  const testing::CliResult info = RunSemfield("info " + (dir / "data").string());
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("from coarse depth"), std::string::npos) << info.output;
  const testing::CliResult rec =
      RunSemfield("reconstruct " + (dir / "data").string() + " -o " + (dir / "rec").string() +
                  " train.steps=4 field.log2_table_size=12 render.target_samples=4096 "
                  "occupancy.resolution=32 extract.resolution=64 output.view_map_stride=4");
  ASSERT_EQ(rec.status, 0) << rec.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "rec" / "mesh_um.ply"));
}

// A folder of vendor TIFFs (Thermo Fisher, 3Q, no npz at all) to a mesh in one command; run
// again, it finds every stage done; with other settings it refuses to mix two runs.
TEST(Cli, RunGoesFromVendorTiffsToAMeshAndResumes) {
  testing::TempDir dir;
  const testing::CliResult sim = RunSemfield(
      "simulate --specimen terrace --size 96 72 --tilt-min -20 --tilt-max 20 --tilt-step 10 "
      "--shadow-rays 4 --detector 3Q --single-axis-stage --tiff fei -o " +
      (dir / "sim").string());
  ASSERT_EQ(sim.status, 0) << sim.output;
  const std::string run = "run " + (dir / "sim" / "tiff").string() + " -o " +
                          (dir / "out").string() +
                          " --downsample 1 train.steps=4 field.log2_table_size=12 "
                          "render.target_samples=4096 occupancy.resolution=32 "
                          "extract.resolution=64 output.view_map_stride=4";
  // Up to the coarse stage (what a batch job does before it asks for the reconstruction's
  // memory), then the same command continues from there.
  const testing::CliResult coarse = RunSemfield(run + " --until coarse");
  ASSERT_EQ(coarse.status, 0) << coarse.output;
  EXPECT_NE(coarse.output.find("run done up to the coarse stage"), std::string::npos)
      << coarse.output;
  EXPECT_EQ(nlohmann::json::parse(testing::Slurp(dir / "out" / "stages.json"))["stages"].size(),
            2u);
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "reconstruction"));
  const testing::CliResult first = RunSemfield(run);
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_NE(first.output.find("stage 2/3 coarse: done"), std::string::npos) << first.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "reconstruction" / "mesh.ply"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "dataset" / "coarse" / "coarse.json"));
  const nlohmann::json record = nlohmann::json::parse(testing::Slurp(dir / "out" / "stages.json"));
  EXPECT_EQ(record["stages"].size(), 3u);
  const std::string scene = testing::Slurp(dir / "out" / "dataset" / "scene.yaml");
  EXPECT_NE(scene.find("detector: 3Q"), std::string::npos) << scene;
  EXPECT_NE(scene.find("segment_azimuths_source: estimated"), std::string::npos) << scene;
  const testing::CliResult again = RunSemfield(run);
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("stage 3/3 reconstruct: done"), std::string::npos) << again.output;
  // A user's notes beside the files are no input; the run continues.
  std::ofstream(dir / "sim" / "tiff" / "notes.txt") << "specimen from batch 7";
  const testing::CliResult with_notes = RunSemfield(run);
  ASSERT_EQ(with_notes.status, 0) << with_notes.output;
  EXPECT_NE(with_notes.output.find("stage 3/3 reconstruct: done"), std::string::npos)
      << with_notes.output;
  // More training steps continue the reconstruction, as reconstruct --resume does.
  std::string longer = run;
  longer.replace(longer.find("train.steps=4"), 13, "train.steps=6");
  const testing::CliResult more = RunSemfield(longer);
  ASSERT_EQ(more.status, 0) << more.output;
  EXPECT_NE(more.output.find("stage 2/3 coarse: done"), std::string::npos) << more.output;
  EXPECT_EQ(nlohmann::json::parse(testing::Slurp(dir / "out/reconstruction/checkpoint/state.json"))
                .at("step")
                .get<int>(),
            6);
  // The folder of files itself as the output: refused (its own lock and manifest would be
  // inputs of the next run).
  std::string into_files = run;
  into_files.replace(into_files.find(" -o ") + 4, (dir / "out").string().size(),
                     (dir / "sim" / "tiff").string());
  const testing::CliResult refused = RunSemfield(into_files);
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("is the folder of files it reads"), std::string::npos)
      << refused.output;
  // Scored against the simulation after registration: the import's frame (the eucentric point
  // at the origin) is the simulator's moved by its rotation centre.
  const testing::CliResult fused = RunSemfield(
      "baseline tsdf " + (dir / "out" / "dataset").string() + " -o " + (dir / "tsdf").string());
  ASSERT_EQ(fused.status, 0) << fused.output;
  const testing::CliResult unaligned =
      RunSemfield("eval " + (dir / "tsdf").string() + " --truth " + (dir / "sim").string());
  EXPECT_NE(unaligned.status, 0);
  const testing::CliResult aligned = RunSemfield("eval " + (dir / "tsdf").string() + " --truth " +
                                                 (dir / "sim").string() + " --align");
  ASSERT_EQ(aligned.status, 0) << aligned.output;
  const nlohmann::json metrics =
      nlohmann::json::parse(testing::Slurp(dir / "tsdf" / "metrics.json"));
  const nlohmann::json simulation =
      nlohmann::json::parse(testing::Slurp(dir / "sim" / "truth" / "simulation.json"));
  const double pixel_um = nlohmann::json::parse(
      testing::Slurp(dir / "out" / "import" / "import_report.json"))["pixel_size_um"];
  // The cameras give the frame exactly; ICP then fits the (96 px) coarse surface, a few pixels.
  for (int i = 0; i < 3; ++i) {
    const double centre = simulation["rotation_centre"][i].get<double>();
    EXPECT_NEAR(metrics["alignment"]["from_cameras"]["translation_um"][i].get<double>(), centre,
                1e-6);
    EXPECT_NEAR(metrics["alignment"]["translation_um"][i].get<double>(), centre, 5 * pixel_um)
        << aligned.output;
  }
  EXPECT_LT(metrics["alignment"]["angle_deg"].get<double>(), 1.0);
  const testing::CliResult other = RunSemfield(run + " --window 9");
  EXPECT_NE(other.status, 0);
  EXPECT_NE(other.output.find("records a run of other files or settings"), std::string::npos)
      << other.output;
  EXPECT_NE(other.output.find("coarse.window was 7, is 9 now"), std::string::npos) << other.output;
}

TEST(Cli, PlanPrintsThirtySevenPoses) {
  const testing::CliResult r = RunSemfield("plan --format csv");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 38);  // header + 37 views
  const testing::CliResult json = RunSemfield("plan --format json --tilt-step 15");
  ASSERT_EQ(json.status, 0);
  EXPECT_NE(json.output.find("\"tilt_deg\": -45.0"), std::string::npos) << json.output;
  EXPECT_NE(RunSemfield("plan --tilt-step 0").status, 0);
}

using testing::Slurp;

// A tiny simulated dataset shared by the reconstruct tests.
class CliReconstruct : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const testing::CliResult r = testing::SimulateTinyTerrace(
        (dir_->path() / "data").string(), "--tilt-min -15 --tilt-max 15 --tilt-step 15");
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Data() { return (dir_->path() / "data").string(); }
  static inline const std::string kSmall =
      " train.steps=40 train.bse_start_step=10 train.shadow_mask_start_step=20 "
      "field.log2_table_size=12"
      " render.target_samples=8192 occupancy.resolution=32 extract.resolution=64 train.log_every=5"
      " output.view_map_stride=4";
  static testing::TempDir* dir_;
};
testing::TempDir* CliReconstruct::dir_ = nullptr;

TEST_F(CliReconstruct, InterruptedAndResumedRunEqualsUninterrupted) {
  const std::filesystem::path straight = dir_->path() / "straight";
  const testing::CliResult a =
      RunSemfield("reconstruct " + Data() + " -o " + straight.string() + kSmall);
  ASSERT_EQ(a.status, 0) << a.output;
  for (const char* file :
       {"mesh.ply", "mesh.obj", "mesh_um.ply", "mesh_um.obj", "mesh_um.stl", "bse_parameters.json",
        "bse_curves.csv", "loss_history.csv", "config.yaml", "run.json", "views/001.npz",
        "views/003_normal.png", "report/index.html", "report/renderings.png", "report/view_002.png",
        "report/bse_model.png", "report/losses.png"})
    EXPECT_TRUE(std::filesystem::exists(straight / file)) << file;
  EXPECT_NE(a.output.find("report: " + (straight / "report" / "index.html").string()),
            std::string::npos)
      << a.output;

  // The same run, stopped with Ctrl-C (SIGINT) once it is stepping, then resumed.
  const std::filesystem::path resumed = dir_->path() / "resumed";
  const std::filesystem::path log = dir_->path() / "interrupted.log";
  const pid_t pid =
      testing::Spawn("reconstruct " + Data() + " -o " + resumed.string() + kSmall, log);
  ASSERT_GT(pid, 0);
  testing::WaitForLog(log, "step    10/40");
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << Slurp(log);
  EXPECT_NE(Slurp(log).find("continue with --resume"), std::string::npos) << Slurp(log);
  ASSERT_FALSE(std::filesystem::exists(resumed / "mesh.ply"));

  const testing::CliResult b =
      RunSemfield("reconstruct " + Data() + " -o " + resumed.string() + kSmall + " --resume");
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_NE(b.output.find("resumed from"), std::string::npos);
  EXPECT_TRUE(Slurp(resumed / "mesh.ply") == Slurp(straight / "mesh.ply"));
  EXPECT_EQ(Slurp(resumed / "bse_parameters.json"), Slurp(straight / "bse_parameters.json"));
  // npz archives carry file times: compare the arrays.
  const NpzArchive maps_a = ReadNpz(resumed / "views/002.npz"),
                   maps_b = ReadNpz(straight / "views/002.npz");
  ASSERT_EQ(maps_a.size(), maps_b.size());
  for (const auto& [name, array] : maps_a) EXPECT_TRUE(array.data == maps_b.at(name).data) << name;
  // The loss history continues where the checkpoint left it: one row per step.
  const std::string history = Slurp(resumed / "loss_history.csv");
  EXPECT_EQ(std::count(history.begin(), history.end(), '\n'), 41);
}

TEST_F(CliReconstruct, ExtractAndHeightmapReadAFinishedRun) {
  const std::filesystem::path run = dir_->path() / "to_extract";
  ASSERT_EQ(RunSemfield("reconstruct " + Data() + " -o " + run.string() + kSmall).status, 0);
  // At the run's own resolution: the run's mesh, byte for byte.
  const testing::CliResult same =
      RunSemfield("extract " + run.string() + " --resolution 64 -o " + (run / "again").string());
  ASSERT_EQ(same.status, 0) << same.output;
  EXPECT_TRUE(Slurp(run / "again" / "mesh.ply") == Slurp(run / "mesh.ply"));
  EXPECT_TRUE(std::filesystem::exists(run / "again" / "mesh_um.ply"));
  EXPECT_EQ(same.output.find("step  "), std::string::npos) << "it trained: " << same.output;
  // Coarser: fewer triangles, in RESULT/extract_32 by default.
  ASSERT_EQ(RunSemfield("extract " + run.string() + " --resolution 32").status, 0);
  const TriangleMesh full = ReadMesh(run / "mesh.ply"),
                     coarse = ReadMesh(run / "extract_32" / "mesh.ply");
  EXPECT_GT(coarse.triangles.size(), 0u);
  EXPECT_LT(coarse.triangles.size(), full.triangles.size() / 2);
  // A region: the part of the surface inside it (to within a voxel of the 64³ grid).
  const testing::CliResult roi = RunSemfield(
      "extract " + run.string() + " --roi -10 -10 -5 10 10 30 -o " + (run / "roi").string());
  ASSERT_EQ(roi.status, 0) << roi.output;
  const TriangleMesh part = ReadMesh(run / "roi" / "mesh.ply");
  ASSERT_GT(part.triangles.size(), 0u);
  EXPECT_LT(part.triangles.size(), full.triangles.size());
  for (const Eigen::Vector3d& v : part.vertices) {
    ASSERT_TRUE(v.x() >= -11 && v.x() <= 11 && v.y() >= -11 && v.y() <= 11) << v.transpose();
  }
  // Not a reconstruction's folder; a region outside the scene.
  const testing::CliResult none = RunSemfield("extract " + dir_->path().string());
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.output.find("dataset.json"), std::string::npos) << none.output;
  const testing::CliResult away =
      RunSemfield("extract " + run.string() + " --roi 900 900 900 1000 1000 1000");
  EXPECT_EQ(away.status, 2);
  EXPECT_NE(away.output.find("does not overlap"), std::string::npos) << away.output;

  // The same run's height map: the untilted view's, as GSF (header checked here; Gwyddion
  // reads it in tests/measure), TIFF and a picture.
  const testing::CliResult map = RunSemfield("heightmap " + run.string());
  ASSERT_EQ(map.status, 0) << map.output;
  const std::string stem = ViewFileStem(2);  // tilts −15°, 0°, 15°: the second looks down
  EXPECT_NE(map.output.find("view " + stem + ": 48x36 px"), std::string::npos) << map.output;
  const std::string gsf = Slurp(run / "heightmaps" / (stem + ".gsf"));
  EXPECT_EQ(gsf.rfind("Gwyddion Simple Field 1.0\nXRes = 48\nYRes = 36\n", 0), 0u)
      << gsf.substr(0, 80);
  EXPECT_EQ(gsf.size() % 4, 0u);
  EXPECT_TRUE(std::filesystem::exists(run / "heightmaps" / (stem + ".tif")));
  EXPECT_TRUE(std::filesystem::exists(run / "heightmaps" / (stem + ".x3p")));
  EXPECT_TRUE(std::filesystem::exists(run / "heightmaps" / (stem + ".png")));

  // Its surface texture (the closed forms are checked in tests/measure): the parameters in
  // the standard's order with units, the filters the defaults chose, the pictures.
  const testing::CliResult texture = RunSemfield("measure " + run.string());
  ASSERT_EQ(texture.status, 0) << texture.output;
  EXPECT_NE(texture.output.find("Sa "), std::string::npos) << texture.output;
  const nlohmann::json record = nlohmann::json::parse(Slurp(run / "measurements" / "surface.json"));
  EXPECT_EQ(record["view"], 2);
  EXPECT_EQ(record["f_operator"], "plane");
  EXPECT_EQ(record["parameters"]["Sq"]["unit"], "µm");
  EXPECT_GT(record["parameters"]["Sq"]["value"].get<double>(), 0.0);
  EXPECT_GE(record["parameters"]["Sz"]["value"].get<double>(),
            record["parameters"]["Sq"]["value"].get<double>());
  EXPECT_GT(record["l_filter"]["nesting_index"].get<double>(),
            record["s_filter"]["nesting_index"].get<double>());
  const std::string table = Slurp(run / "measurements" / "surface.csv");
  EXPECT_EQ(table.rfind("parameter,value,unit,meaning\nSa,", 0), 0u) << table.substr(0, 80);
  EXPECT_TRUE(std::filesystem::exists(run / "measurements" / "surface.png"));
  EXPECT_TRUE(std::filesystem::exists(run / "measurements" / "surface_mr.png"));
  const testing::CliResult outside =
      RunSemfield("measure " + run.string() + " --rectangle 500 500 600 600");
  EXPECT_EQ(outside.status, 2);
  EXPECT_NE(outside.output.find("setting 'rectangle'"), std::string::npos) << outside.output;
  const testing::CliResult wide = RunSemfield("measure " + run.string() + " --lambda-c 1000");
  EXPECT_EQ(wide.status, 2);
  EXPECT_NE(wide.output.find("setting 'lambda_c'"), std::string::npos) << wide.output;
  const testing::CliResult word = RunSemfield("measure " + run.string() + " --lambda-s fine");
  EXPECT_EQ(word.status, 2);
  EXPECT_NE(word.output.find("--lambda-s"), std::string::npos) << word.output;

  // The report again, of another view and beside a compared folder that has no metrics.
  const testing::CliResult report =
      RunSemfield("report " + run.string() + " --view 1 --compare " + (run / "roi").string());
  ASSERT_EQ(report.status, 0) << report.output;
  EXPECT_TRUE(std::filesystem::exists(run / "report" / "view_001.png"));
  EXPECT_NE(Slurp(run / "report" / "index.html").find("has no metrics.json"), std::string::npos);
  EXPECT_NE(Slurp(run / "report" / "index.html").find("Surface texture: surface"),
            std::string::npos);
  const testing::CliResult no_report = RunSemfield("report " + dir_->path().string());
  EXPECT_EQ(no_report.status, 2);
  EXPECT_NE(no_report.output.find("dataset.json"), std::string::npos) << no_report.output;
  EXPECT_EQ(RunSemfield("report " + run.string() + " --view 9").status, 2);
  const testing::CliResult bad_view = RunSemfield("heightmap " + run.string() + " --view 99");
  EXPECT_EQ(bad_view.status, 2);
  EXPECT_NE(bad_view.output.find("setting 'view'"), std::string::npos) << bad_view.output;
}

TEST_F(CliReconstruct, ProfileReadsTheTerracesLayersAndNamesBadInput) {
  // The truth itself as the result: its profile equals the truth's, and the layers read 0.5 µm.
  const std::filesystem::path result = dir_->path() / "truth_as_result";
  std::filesystem::create_directories(result);
  std::filesystem::copy_file(std::filesystem::path(Data()) / "truth" / "mesh.ply",
                             result / "mesh_um.ply");
  const testing::CliResult r =
      RunSemfield("profile " + result.string() + " --from 0 3 --to 0 20 --truth " + Data());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("rms height difference from the truth: 0.0000 µm"), std::string::npos)
      << r.output;
  const std::string csv = Slurp(result / "profiles" / "profile.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "s_um,x_um,y_um,z_um,truth_z_um");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 1135);  // 17 µm, one per 0.015 µm
  std::istringstream steps(Slurp(result / "profiles" / "profile_steps.csv"));
  std::string line;
  std::getline(steps, line);
  EXPECT_EQ(line, "source,s_um,from_um,to_um,level_height_um,height_across_um");
  int from_result = 0, from_truth = 0;
  while (std::getline(steps, line)) {
    const std::string source = line.substr(0, line.find(','));
    (source == "truth" ? from_truth : from_result) += 1;
    // The fifth field: the height tread to tread.
    std::size_t at = 0;
    for (int k = 0; k < 4; ++k) at = line.find(',', at) + 1;
    EXPECT_NEAR(std::stod(line.substr(at)), -0.5, 0.01) << line;
  }
  EXPECT_EQ(from_result, 10);  // between the 11 treads from r = 6.1 to 19.6 µm
  EXPECT_EQ(from_truth, 10);
  EXPECT_TRUE(std::filesystem::file_size(result / "profiles" / "profile.png") > 10000);
  // Its roughness (ISO 21920-2): 17 µm give λc 2.5 µm (the preferred value at most a sixth),
  // an evaluation length of 14.5 µm in 5 sections; the truth, the same mesh, reads the same.
  const nlohmann::json roughness =
      nlohmann::json::parse(Slurp(result / "profiles" / "profile_roughness.json"));
  EXPECT_EQ(roughness["reconstruction"]["lambda_c"], 2.5);
  EXPECT_NEAR(roughness["reconstruction"]["evaluation_length"].get<double>(), 14.5, 1e-6);
  EXPECT_EQ(roughness["reconstruction"]["sections"], 5);
  const double ra = roughness["reconstruction"]["parameters"]["Ra"]["value"];
  EXPECT_GT(ra, 0.0);
  EXPECT_EQ(roughness["truth"]["parameters"]["Ra"]["value"], ra);
  EXPECT_NE(r.output.find("roughness (ISO 21920-2"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(result / "profiles" / "profile_roughness.png"));
  // Too few samples for the default cutoff: the heights and steps still, with a note.
  const testing::CliResult sparse = RunSemfield("profile " + result.string() +
                                                " --from 0 3 --to 0 20 --samples 17 --name sparse");
  EXPECT_EQ(sparse.status, 0) << sparse.output;
  EXPECT_NE(sparse.output.find("no roughness"), std::string::npos) << sparse.output;
  const testing::CliResult long_cutoff =
      RunSemfield("profile " + result.string() + " --from 0 3 --to 0 20 --lambda-c 10");
  EXPECT_EQ(long_cutoff.status, 2);
  EXPECT_NE(long_cutoff.output.find("setting 'lambda_c'"), std::string::npos) << long_cutoff.output;

  const std::string empty = (dir_->path() / "no_mesh").string();
  std::filesystem::create_directories(empty);
  const testing::CliResult missing = RunSemfield("profile " + empty + " --from 0 0 --to 1 1");
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.output.find("mesh_um.ply: not found"), std::string::npos) << missing.output;
  const testing::CliResult off =
      RunSemfield("profile " + result.string() + " --from 500 500 --to 600 500");
  EXPECT_EQ(off.status, 2);
  EXPECT_NE(off.output.find("misses the mesh"), std::string::npos) << off.output;
  const testing::CliResult name =
      RunSemfield("profile " + result.string() + " --from 0 0 --to 1 1 --name ../x");
  EXPECT_EQ(name.status, 2);
  EXPECT_NE(name.output.find("setting 'name'"), std::string::npos) << name.output;
  EXPECT_EQ(RunSemfield("profile " + result.string() + " --from 0 0 --to 1 1 --smoothing 0").status,
            2);
  // A line beyond any specimen is refused by name (it aborted in the ray caster before).
  const testing::CliResult far =
      RunSemfield("profile " + result.string() + " --from 0 0 --to 1e20 0");
  EXPECT_EQ(far.status, 2) << far.output;
  EXPECT_NE(far.output.find("setting 'to'"), std::string::npos) << far.output;
}

TEST(CliMeasure, APinholeViewHasNoHeightMapToMeasure) {
  testing::TempDir dir;
  const std::string data = (dir.path() / "pinhole").string();
  ASSERT_EQ(
      testing::SimulateTinyTerrace(data, "--projection pinhole --views none:0,x:-20,x:20").status,
      0);
  const std::string result = (dir.path() / "tsdf").string();
  ASSERT_EQ(RunSemfield("baseline tsdf " + data + " -o " + result).status, 0);
  const testing::CliResult r = RunSemfield("measure " + result);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("setting 'view'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pinhole"), std::string::npos) << r.output;
}

TEST_F(CliReconstruct, EstimateGivesTheRunsMemoryAndATimedStep) {
  const testing::CliResult e =
      RunSemfield("estimate " + Data() + kSmall + " --calibration-steps 2 --json");
  ASSERT_EQ(e.status, 0) << e.output;
  const nlohmann::json estimate = nlohmann::json::parse(e.output.substr(e.output.find('{')));
  EXPECT_EQ(estimate["steps"], 40);
  EXPECT_EQ(estimate["measured_steps"], 2);
  EXPECT_GT(estimate["seconds_per_step"].get<double>(), 0.0);
  EXPECT_NEAR(
      estimate["seconds"].get<double>(),
      estimate["setup_seconds"].get<double>() + 40 * estimate["seconds_per_step"].get<double>(),
      1e-6);
  // The same memory estimate the reconstruction checks and logs.
  const testing::CliResult run = RunSemfield("reconstruct " + Data() + " -o " +
                                             (dir_->path() / "estimated").string() + kSmall);
  ASSERT_EQ(run.status, 0) << run.output;
  const double gib = estimate["memory_bytes"].get<double>() / (1024.0 * 1024 * 1024);
  EXPECT_NE(run.output.find(fmt::format("memory: an estimated {:.2f} GiB", gib)), std::string::npos)
      << run.output;
  // The memory alone (a batch's request), the same bytes without timing a step.
  const testing::CliResult memory =
      RunSemfield("estimate " + Data() + kSmall + " --memory-only --json");
  ASSERT_EQ(memory.status, 0) << memory.output;
  const nlohmann::json memory_only =
      nlohmann::json::parse(memory.output.substr(memory.output.find('{')));
  EXPECT_EQ(memory_only["memory_bytes"], estimate["memory_bytes"]);
  EXPECT_FALSE(memory_only.contains("seconds_per_step"));
  const testing::CliResult text =
      RunSemfield("estimate " + Data() + kSmall + " --calibration-steps 1");
  ASSERT_EQ(text.status, 0) << text.output;
  EXPECT_NE(text.output.find("for a batch job: --mem="), std::string::npos) << text.output;
  const testing::CliResult bad = RunSemfield("estimate " + Data() + " train.stepz=3");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.output.find("train.stepz"), std::string::npos) << bad.output;
}

TEST_F(CliReconstruct, BadSettingsAndDatasetsAreClearErrors) {
  const std::string out = (dir_->path() / "bad").string();
  auto expect_error = [&](const std::string& args, const std::string& mention) {
    const testing::CliResult r = RunSemfield(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(mention), std::string::npos) << args << "\n" << r.output;
  };
  expect_error("reconstruct " + Data() + " -o " + out + " train.stepz=10", "train.stepz");
  expect_error("reconstruct " + Data() + " -o " + out + " train.steps=0", "train.steps");
  expect_error("reconstruct " + Data() + " -o " + out + " loss.bse=lots", "loss.bse");
  expect_error("reconstruct " + Data() + " -o " + out + " train.gradient_mode=magic",
               "full, simplified, single-view");
  expect_error("reconstruct " + Data() + " -o " + out + " just-a-word", "key=value");
  expect_error("reconstruct " + (dir_->path() / "nowhere").string() + " -o " + out,
               "does not exist");
  std::ofstream(dir_->path() / "bad.yaml") << "train:\n  steps: 10\n  speed: fast\n";
  expect_error(
      "reconstruct " + Data() + " -o " + out + " --config " + (dir_->path() / "bad.yaml").string(),
      "train.speed");
  std::ofstream(dir_->path() / "good.yaml") << "train:\n  steps: 3\nloss:\n  bse: 0\n";
  expect_error("reconstruct " + Data() + " -o " + out + " --resume --config " +
                   (dir_->path() / "good.yaml").string(),
               "checkpoint");
}

// Settings whose memory cannot fit are refused before the run takes its folder, naming the
// setting and the estimate (instead of std::bad_alloc or SIGABRT minutes into the run);
// so is a config file of aliases that expand without bound.
TEST_F(CliReconstruct, WhatCannotFitInMemoryIsRefusedBeforeAnythingIsWritten) {
  const std::filesystem::path out = dir_->path() / "too_big";
  auto expect_refused = [&](const std::string& args, const std::string& environment,
                            const std::string& mention) {
    const testing::CliResult r = RunSemfield(args, environment);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(mention), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  };
  const std::string run = "reconstruct " + Data() + " -o " + out.string() + kSmall;
  // Samples per step that no machine's memory holds, refused on whatever this machine has.
  expect_refused(run + " render.max_rays=16777216 render.target_samples=1099511627776", "",
                 "setting 'render.target_samples' (one step's samples");
  expect_refused(run + " field.log2_table_size=22 field.levels=24 field.features=8",
                 "SEMFIELD_MEMORY_LIMIT=2G", "setting 'field.log2_table_size' (hash-grid tables");
  expect_refused(run + " occupancy.resolution=1024", "SEMFIELD_MEMORY_LIMIT=2G",
                 "setting 'occupancy.resolution'");
  expect_refused(run + " extract.resolution=4096", "SEMFIELD_MEMORY_LIMIT=1G",
                 "setting 'extract.resolution'");
  std::string bomb = "a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
  for (int level = 1; level <= 9; ++level) {
    bomb += "a" + std::to_string(level) + ": &a" + std::to_string(level) + " [";
    for (int i = 0; i < 9; ++i) bomb += (i ? ", *a" : "*a") + std::to_string(level - 1);
    bomb += "]\n";
  }
  std::ofstream(dir_->path() / "bomb.yaml") << bomb;
  expect_refused(run + " --config " + (dir_->path() / "bomb.yaml").string(), "",
                 "bomb.yaml: more than 100000 YAML nodes");

  // eval: the samples of both surfaces.
  const std::filesystem::path result = dir_->path() / "tiny_result";
  const testing::CliResult made = RunSemfield("reconstruct " + Data() + " -o " + result.string() +
                                              kSmall + " train.steps=2 output.view_map_stride=0");
  ASSERT_EQ(made.status, 0) << made.output;
  const testing::CliResult eval =
      RunSemfield("eval " + result.string() + " --truth " + Data() + " --samples 2000000000");
  EXPECT_EQ(eval.status, 2) << eval.output;
  EXPECT_NE(eval.output.find("setting 'eval.samples' (samples of both surfaces"), std::string::npos)
      << eval.output;
}

// Every key that config.yaml lists, set to a value no setting accepts, is refused with exit 2
// and a message naming that key: the ranges are checked once (ReconstructionOptions::Check),
// under the names the user typed, and nothing is written.
TEST_F(CliReconstruct, EveryKeysBadValueNamesTheKey) {
  const std::filesystem::path good = dir_->path() / "good_config";
  const testing::CliResult r =
      RunSemfield("reconstruct " + Data() + " -o " + good.string() + kSmall + " train.steps=1");
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream config(good / "config.yaml");
  int keys = 0;
  for (std::string line; std::getline(config, line);) {
    const std::string key = line.substr(0, line.find(':'));
    const std::filesystem::path out = dir_->path() / ("bad_" + key);
    const testing::CliResult bad =
        RunSemfield("reconstruct " + Data() + " -o " + out.string() + " " + key + "=-50");
    EXPECT_EQ(bad.status, 2) << key << "\n" << bad.output;
    EXPECT_NE(bad.output.find("setting '" + key + "'"), std::string::npos) << bad.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << key;
    ++keys;
  }
  EXPECT_GT(keys, 50);
}

}  // namespace
}  // namespace semfield
