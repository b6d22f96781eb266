#include "semfield/train/trainer.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/eval/bse_metrics.h"
#include "semfield/io/dataset.h"
#include "semfield/io/npz.h"
#include "semfield/mesh/extract.h"
#include "support/small_pollen.h"
#include "support/small_terrace.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

// Few steps and a small table, the schedule scaled to match (the terrace and the particle).
TrainingOptions SmallOptions(int steps) {
  TrainingOptions o;
  o.steps = steps;
  o.field.log2_table_size = 15;
  o.rays.target_samples = 32768;
  o.rays.initial_rays = 256;
  o.bse_start_step = steps / 3;
  o.shadow_mask_start_step = 2 * steps / 3;
  o.schedule.warmup_steps = steps / 10;
  o.occupancy.resolution = 64;
  return o;
}

// A small simulated TPL terrace: 9 views (tilts −20°…20° in 10° steps about both axes),
// 96×72 px, with ground-truth depth and normal maps.
class SmallTerrace : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    StagePlanOptions stage;
    stage.tilt_min_deg = -20;
    stage.tilt_max_deg = 20;
    stage.tilt_step_deg = 10;
    testing::SimulateSmallTerrace(dir_->path(), stage);
  }
  static void TearDownTestSuite() { delete dir_; }

  static testing::TempDir* dir_;
};
testing::TempDir* SmallTerrace::dir_ = nullptr;

// Field values at fixed random points of the training box.
std::vector<float> Probe(const Model& model) {
  FieldScratch scratch;
  std::mt19937 rng(9);
  const SceneBox& box = model.scene().training_box;
  std::vector<float> points(3 * 1000), f(1000);
  for (int i = 0; i < 1000; ++i)
    for (int k = 0; k < 3; ++k)
      points[3 * i + k] = static_cast<float>(
          box.lo[k] + (box.hi[k] - box.lo[k]) * std::uniform_real_distribution<>(0, 1)(rng));
  model.field().Forward(points.data(), 1000, f.data(), scratch);
  return f;
}

TEST_F(SmallTerrace, ResumeEqualsUninterrupted) {
  const Dataset dataset = ReadDataset(dir_->path());
  TrainingOptions options = SmallOptions(24);
  options.occupancy.update_interval = 4;
  Model straight(dataset, options);
  Trainer straight_trainer(straight, options);
  while (!straight_trainer.Done()) straight_trainer.Step();

  testing::TempDir checkpoint;
  {
    Model first(dataset, options);
    Trainer trainer(first, options);
    for (int i = 0; i < 10; ++i) trainer.Step();
    trainer.SaveCheckpoint(checkpoint.path());
  }
  Model resumed(dataset, options);
  Trainer trainer(resumed, options);
  trainer.LoadCheckpoint(checkpoint.path());
  EXPECT_EQ(trainer.step(), 10);
  EXPECT_EQ(resumed.step(), 10);
  while (!trainer.Done()) trainer.Step();
  EXPECT_EQ(Probe(resumed), Probe(straight));  // bit for bit
  EXPECT_EQ(resumed.s(), straight.s());
  EXPECT_EQ(resumed.bse_parameters().d, straight.bse_parameters().d);
}

// A checkpoint written before a setting existed resumes under the value that behaves as the
// code before it did, and only under that value.
TEST_F(SmallTerrace, ACheckpointFromBeforeASettingResumesUnderItsOldBehaviour) {
  const Dataset dataset = ReadDataset(dir_->path());
  TrainingOptions options = SmallOptions(4);
  testing::TempDir checkpoint;
  {
    Model model(dataset, options);
    Trainer trainer(model, options);
    trainer.Step();
    trainer.SaveCheckpoint(checkpoint.path());
  }
  std::ifstream in(checkpoint / "state.json");
  nlohmann::json state = nlohmann::json::parse(in);
  in.close();
  ASSERT_EQ(state["settings"].erase("render.step_pixels"), 1u);
  std::ofstream(checkpoint / "state.json") << state.dump();
  {
    Model model(dataset, options);
    Trainer trainer(model, options);
    EXPECT_NO_THROW(trainer.LoadCheckpoint(checkpoint.path()));
    EXPECT_EQ(trainer.step(), 1);
  }
  options.step_pixels = 0.1;
  Model model(dataset, options);
  Trainer trainer(model, options);
  try {
    trainer.LoadCheckpoint(checkpoint.path());
    ADD_FAILURE() << "a checkpoint from before render.step_pixels resumed under 0.1";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("render.step_pixels 0 in the checkpoint, 0.1 now"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(SmallTerrace, CorruptCheckpointIsRejected) {
  const Dataset dataset = ReadDataset(dir_->path());
  const TrainingOptions options = SmallOptions(4);
  testing::TempDir checkpoint;
  Model model(dataset, options);
  Trainer trainer(model, options);
  trainer.Step();
  trainer.SaveCheckpoint(checkpoint.path());
  const std::vector<float> before = Probe(model);
  {
    // A state.json without one of its keys is a corrupt file, not an internal error.
    std::ifstream in(checkpoint / "state.json");
    nlohmann::json state = nlohmann::json::parse(in);
    state.erase("ray_budget");
    testing::TempDir partial;
    fs::copy(checkpoint.path(), partial.path(), fs::copy_options::recursive);
    std::ofstream(partial / "state.json") << state.dump();
    Model other_model(dataset, options);
    Trainer other(other_model, options);
    try {
      other.LoadCheckpoint(partial.path());
      ADD_FAILURE() << "a state.json without ray_budget was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("state.json: corrupt"), std::string::npos) << e.what();
    }
  }
  fs::resize_file(checkpoint / "params.bin", fs::file_size(checkpoint / "params.bin") / 2);
  Model other_model(dataset, options);
  Trainer other(other_model, options);
  EXPECT_THROW(other.LoadCheckpoint(checkpoint.path()), InputError);
  EXPECT_THROW(other.LoadCheckpoint(checkpoint / "missing"), InputError);
  // A truncated parameter file leaves the model as it was.
  EXPECT_THROW(model.Load(checkpoint.path()), InputError);
  EXPECT_EQ(Probe(model), before);
}

// However many rays the budget allows, a step marches no more than twice its sample target
// (plus one ray): the memory estimate relies on it. The rays past it are dropped.
TEST_F(SmallTerrace, AStepsSamplesAreHeldToTwiceTheTarget) {
  const Dataset dataset = ReadDataset(dir_->path());
  TrainingOptions options = SmallOptions(2);
  options.rays.initial_rays = options.rays.max_rays = 8192;
  options.rays.target_samples = 3000;
  options.solid_prior.enabled = false;  // its points are a fixed part of the estimate
  Model model(dataset, options);
  Trainer trainer(model, options);
  const StepStats stats = trainer.Step();
  const double longest_ray = 2 * std::sqrt(3.0) * 5 / model.march_step() + 2;
  EXPECT_LE(stats.samples, 6000);
  EXPECT_GT(stats.samples, 6000 - longest_ray);
  EXPECT_LT(stats.rays, 8192);
  EXPECT_GT(stats.rays, 6000 / longest_ray);
  EXPECT_TRUE(std::isfinite(stats.loss));
  // The estimate counts the step at that bound: twice the samples, twice the bytes.
  auto samples_item = [&](const TrainingOptions& o) {
    const MemoryEstimate estimate = EstimateTrainingMemory(o, dataset);
    for (const auto& item : estimate.items())
      if (item.setting == "render.target_samples") return item.bytes;
    return 0.0;
  };
  TrainingOptions doubled = options;
  doubled.rays.target_samples *= 2;
  EXPECT_NEAR(samples_item(doubled) / samples_item(options), 2.0, 0.1);
}

// A step's phases (run.json's seconds.training_phases) are laps within the step's own time:
// none negative, together no more than it, and the ones every step runs took some time.
TEST_F(SmallTerrace, AStepsPhasesLieWithinItsTime) {
  const Dataset dataset = ReadDataset(dir_->path());
  const TrainingOptions options = SmallOptions(2);
  Model model(dataset, options);
  Trainer trainer(model, options);
  const StepStats stats = trainer.Step();
  const StepPhases& p = stats.phases;
  const double parts[] = {p.occupancy, p.rays,      p.march,         p.field,
                          p.losses,    p.optimiser, p.field_backward};
  double sum = 0;
  for (double part : parts) {
    EXPECT_GE(part, 0);
    sum += part;
  }
  EXPECT_LE(sum, stats.seconds);
  for (double part : {p.occupancy, p.march, p.field, p.field_backward, p.optimiser})
    EXPECT_GT(part, 0);
  StepPhases total;
  total += p;
  total += p;
  EXPECT_EQ(total.field, 2 * p.field);
  EXPECT_EQ(total.optimiser, 2 * p.optimiser);
}

// Δ is held to render.step_pixels pixel footprints at the scene's centre: the 96-px views'
// pixels are coarse, so at 3 of them SPEC's Δ stands; at a tenth of one Δ is that tenth, in
// training units; render.step_pixels = 0 leaves render.step as it is.
TEST_F(SmallTerrace, TheMarchStepIsHeldToPixelFootprints) {
  const Dataset dataset = ReadDataset(dir_->path());
  TrainingOptions options = SmallOptions(1);
  options.step_pixels = 3;
  EXPECT_EQ(Model(dataset, options).march_step(), options.march.step);
  options.step_pixels = 0.1;
  const Model fine(dataset, options);
  const double pixel = dataset.views.front().camera.PixelSizeX();  // orthographic, all alike
  EXPECT_NEAR(fine.march_step(), 0.1 * pixel * fine.scene().frame.scale, 1e-12);
  EXPECT_LT(fine.march_step(), 0.5 * options.march.step);
  options.step_pixels = 0;
  options.march.step = 1e-3;
  EXPECT_EQ(Model(dataset, options).march_step(), 1e-3);
}

// A step whose rays meet no occupied cell (an empty grid, as a corrupt checkpoint's fuzzed
// occupancy had it) trains on nothing and stays finite, without a logic_error.
// L_depth composited at its bound (loss.depth_max_s_times_step / Δ) while the learned s is
// sharper: the field's step is the one a field at that s takes, depth alone training (the
// other terms do not depend on s; every cell occupied and rays through the solid, so that
// both march the same samples).
TEST_F(SmallTerrace, TheDepthTermAtItsBoundIsTheDepthOfAFieldThatSharp) {
  const Dataset dataset = ReadDataset(dir_->path());
  TrainingOptions options = SmallOptions(4);
  options.weights = LossWeights::For(SpecimenClass::kTPL);
  options.weights->bse = options.weights->reg = 0;
  options.occupancy.threshold = 0;
  options.occupancy.stop_transmittance = 0;
  options.s_learning_rate = 0;
  const double step = Model(dataset, options).march_step();
  const double bound = options.depth_max_s_times_step / step;
  auto field_after_a_step = [&](double s, double bound_times_step) {
    options.initial_variance = std::log(s) / 10;
    options.depth_max_s_times_step = bound_times_step;
    Model model(dataset, options);
    Trainer trainer(model, options);
    trainer.Step();
    trainer.Step();
    return Probe(model);
  };
  const std::vector<float> bounded = field_after_a_step(3 * bound, 20);
  const std::vector<float> that_sharp = field_after_a_step(bound, 0);
  const std::vector<float> sharper = field_after_a_step(3 * bound, 0);
  double same = 0, apart = 0;
  for (std::size_t i = 0; i < bounded.size(); ++i) {
    same = std::max(same, static_cast<double>(std::abs(bounded[i] - that_sharp[i])));
    apart = std::max(apart, static_cast<double>(std::abs(sharper[i] - that_sharp[i])));
  }
  EXPECT_LT(same, 1e-5) << "largest difference in f at 1000 points";
  EXPECT_GT(apart, 100 * same + 1e-5);
}

TEST_F(SmallTerrace, AStepWithoutSamplesIsFinite) {
  const Dataset dataset = ReadDataset(dir_->path());
  const TrainingOptions options = SmallOptions(4);
  Model model(dataset, options);
  Trainer trainer(model, options);
  trainer.Step();
  model.occupancy().SetState(std::vector<std::byte>(model.occupancy().StateSize()));
  model.occupancy().RefreshBits();
  const StepStats stats = trainer.Step();
  EXPECT_EQ(stats.samples, 0);
  EXPECT_TRUE(std::isfinite(stats.loss)) << stats.loss;
  EXPECT_EQ(model.occupancy().OccupiedFraction(), 0);
}

// Depth the renderer cannot reach is no target: values meant as "none" (−1e30) are dropped
// and counted; a scene box away from the data is refused before anything trains.
TEST_F(SmallTerrace, DepthOutsideTheSceneBoxIsNoTarget) {
  Dataset dataset = ReadDataset(dir_->path());
  const TrainingOptions options = SmallOptions(2);
  dataset.views[0].depth(3, 4) = -1e30f;
  dataset.views[2].depth(10, 20) = 1e30f;
  const Model model(dataset, options);
  EXPECT_EQ(model.scene().depth_outside_box, 2);
  EXPECT_TRUE(std::isnan(model.scene().views[0].depth(3, 4)));
  EXPECT_TRUE(std::isnan(model.scene().views[2].depth(10, 20)));
  EXPECT_FALSE(std::isnan(model.scene().views[0].depth(3, 5)));

  const SceneBox box = DatasetSceneBox(dataset, options.scene_box);
  const Eigen::Vector3d shift(0, 0, 10 * (box.hi - box.lo).maxCoeff());
  dataset.manifest.scene_box = SceneBox{box.lo + shift, box.hi + shift};
  try {
    const Model far(dataset, options);
    ADD_FAILURE() << "a scene box away from the data was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not where the data is"), std::string::npos) << e.what();
  }
}

// The ablations of SPEC §6 train what they say: `simplified` learns c and d and keeps g ≡ 1,
// e ≡ 0; `single-view` learns no detector model and pulls the normals towards its targets.
TEST_F(SmallTerrace, GradientModesLearnWhatTheyClaim) {
  const Dataset dataset = ReadDataset(dir_->path());
  TrainingOptions options = SmallOptions(60);
  options.bse_start_step = 20;
  options.shadow_mask_start_step = 40;
  auto train = [&](GradientMode mode, std::vector<double>* normal_loss) {
    options.gradient_mode = mode;
    auto model = std::make_unique<Model>(dataset, options);
    Trainer trainer(*model, options);
    while (!trainer.Done()) {
      const StepStats s = trainer.Step();
      if (normal_loss && s.step >= options.bse_start_step) normal_loss->push_back(s.normal);
    }
    return model;
  };
  const auto full = train(GradientMode::kFull, nullptr);
  const BseParameters f = full->bse_parameters();
  EXPECT_NE(f.e, std::vector<double>(4, 0.0));
  EXPECT_NE(f.p[0], 0.0);

  const auto simplified = train(GradientMode::kSimplified, nullptr);
  const BseParameters p = simplified->bse_parameters();
  EXPECT_EQ(p.e, std::vector<double>(4, 0.0));
  for (double pk : p.p) EXPECT_EQ(pk, 0.0);
  EXPECT_NE(p.d, std::vector<double>(4, 0.0));
  EXPECT_NE(p.c, BseParameters::Initial(4).c);

  std::vector<double> normal_loss;
  const auto single = train(GradientMode::kSingleView, &normal_loss);
  const BseParameters initial = BseParameters::Initial(4), q = single->bse_parameters();
  EXPECT_EQ(q.c, initial.c);
  EXPECT_EQ(q.d, initial.d);
  ASSERT_EQ(normal_loss.size(), 40u);
  auto mean = [](auto first, auto last) {
    return std::accumulate(first, last, 0.0) / (last - first);
  };
  const double early = mean(normal_loss.begin(), normal_loss.begin() + 10);
  const double late = mean(normal_loss.end() - 10, normal_loss.end());
  std::printf("single-view normal loss: steps 20-29 %.4f, 50-59 %.4f\n", early, late);
  EXPECT_GT(early, 0.0);
  EXPECT_LT(late, early);
}

// Mean depth and normal errors against the simulator's truth, over pixels of every view
// that see the specimen.
struct Errors {
  double depth = 0;         // training units
  double coarse_depth = 0;  // of the coarse geometry the trainer starts from
  double normal_deg = 0;
};

void Train(Model& model, const TrainingOptions& options) {
  Trainer trainer(model, options);
  while (!trainer.Done()) trainer.Step();
}

// Against the simulator's truth at every other pixel with a depth target: rays composited
// (within windows near `surface` if given), or cast onto `surface` with `cast`.
Errors Measure(const Model& model, const Dataset& dataset, const fs::path& root,
               const RayCaster* surface = nullptr, bool cast = false) {
  Errors e;
  std::int64_t n = 0;
  const TrainingScene& scene = model.scene();
  for (std::size_t v = 0; v < dataset.views.size(); ++v) {
    const NpzArchive truth = ReadNpz(root / "truth" / (ViewFileStem(v + 1) + ".npz"));
    const FloatImage z = ToFloatImage(truth.at("depth_map"), "depth");
    const NpyArray& normals = truth.at("normal_map");
    std::vector<Ray> rays;
    std::vector<int> pixels;
    for (int r = 0; r < z.rows(); r += 2)
      for (int c = 0; c < z.cols(); c += 2) {
        // Pixels with a depth target: their coarse point lies in the scene box (which leaves
        // out the substrate beyond the views' common field).
        if (std::isnan(z(r, c)) || std::isnan(scene.views[v].depth(r, c))) continue;
        rays.push_back(scene.PixelRay(static_cast<int>(v), c, r));
        pixels.push_back(r * static_cast<int>(z.cols()) + c);
      }
    const auto rendered = cast ? model.CastRays(rays, *surface) : model.RenderRays(rays, surface);
    const FloatImage truth_distance =
        RayDistanceDepth(dataset.views[v].camera, z) * static_cast<float>(scene.frame.scale);
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const int p = pixels[i];
      e.depth += std::abs(rendered[i].depth - truth_distance.data()[p]);
      e.coarse_depth += std::abs(scene.views[v].depth.data()[p] - truth_distance.data()[p]);
      float nt[3];
      std::memcpy(nt, normals.data.data() + 12 * p, 12);
      const double cosine = rendered[i].normal.dot(Eigen::Vector3f(nt[0], nt[1], nt[2]));
      e.normal_deg += std::acos(std::clamp(cosine, -1.0, 1.0)) * 180 / M_PI;
      ++n;
    }
  }
  e.depth /= n;
  e.coarse_depth /= n;
  e.normal_deg /= n;
  return e;
}

// Φ starts from the dataset's detector guess when it has one (train.detector_guess), and from
// SPEC §6's start otherwise, when told not to, and in the gradient-mode ablations.
TEST_F(SmallTerrace, PhiStartsFromTheDatasetsDetectorGuess) {
  Dataset dataset = ReadDataset(dir_->path());
  const DetectorGuess guess{
      {0.4, 0.41, 0.42, 0.43}, {0.2, 0.21, 0.22, 0.23}, {0.1, 0.11, 0.12, 0.13}};
  dataset.manifest.detector_guess = guess;
  TrainingOptions options = SmallOptions(10);
  auto start = [&] { return Model(dataset, options).bse_parameters(); };
  const BseParameters guessed = start();
  for (int i = 0; i < 4; ++i) {
    EXPECT_FLOAT_EQ(guessed.c[i], guess.c[i]);
    EXPECT_FLOAT_EQ(guessed.d[i], guess.d[i]);
    EXPECT_FLOAT_EQ(guessed.e[i], guess.e[i]);
  }
  for (double p : guessed.p) EXPECT_EQ(p, 0.0);
  const BseParameters spec = BseParameters::Initial(4);
  options.detector_guess = false;
  EXPECT_EQ(start().c, spec.c);
  options.detector_guess = true;
  options.gradient_mode = GradientMode::kSimplified;
  EXPECT_EQ(start().e, spec.e);
  EXPECT_EQ(start().d, spec.d);
}

TEST_F(SmallTerrace, TrainingBeatsTheCoarseGeometryAndBseHelps) {
  FieldScratch scratch;
  const Dataset dataset = ReadDataset(dir_->path());
  TrainingOptions options = SmallOptions(300);
  Model with_bse(dataset, options);
  Train(with_bse, options);
  const Errors full = Measure(with_bse, dataset, dir_->path());

  options.weights = LossWeights::For(SpecimenClass::kTPL);
  options.weights->bse = 0;
  options.weights->reg = 0;
  Model depth_only(dataset, options);
  Train(depth_only, options);
  const Errors plain = Measure(depth_only, dataset, dir_->path());

  // The learned detector model approaches the simulator's Φ̄ (SPEC §10 E_BSE).
  std::ifstream in(dir_->path() / "truth" / "bse_parameters.json");
  const nlohmann::json truth_json = nlohmann::json::parse(in);
  BseParameters truth = BseParameters::Initial(4);
  truth.c = truth_json["c"].get<std::vector<double>>();
  truth.d = truth_json["d"].get<std::vector<double>>();
  truth.e = truth_json["e"].get<std::vector<double>>();
  for (int k = 0; k < 4; ++k) truth.p[k] = truth_json["p"][k].get<double>();
  const double e_bse = BseModelError(with_bse.bse_model(), truth, with_bse.bse_parameters());
  const double e_bse_start = BseModelError(with_bse.bse_model(), truth, BseParameters::Initial(4));
  std::printf("E_BSE: start %.4f, learned %.4f\n", e_bse_start, e_bse);
  EXPECT_LT(e_bse, 0.25 * e_bse_start);
  std::printf(
      "depth error: coarse %.4f, depth-only %.4f, full %.4f (training units); normal error: "
      "depth-only %.2f°, full %.2f°\n",
      full.coarse_depth, plain.depth, full.depth, plain.normal_deg, full.normal_deg);
  EXPECT_LT(full.depth, 0.8 * full.coarse_depth);
  EXPECT_LT(full.normal_deg, plain.normal_deg);

  // The view maps' fast path (compositing only near the extracted zero level set) agrees
  // with compositing the whole ray: the same pixels hit, the same depth and normal.
  const TrainingScene& scene = with_bse.scene();
  TriangleMesh surface_mesh =
      ExtractSurface(with_bse.Sdf(), scene.training_box, ExtractionOptions{.resolution = 192});
  const RayCaster surface(surface_mesh, false);
  std::vector<Ray> rays;
  for (int r = 0; r < scene.height; ++r)
    for (int c = 0; c < scene.width; ++c) rays.push_back(scene.PixelRay(4, c, r));
  const auto composited = with_bse.RenderRays(rays);
  const auto cast = with_bse.RenderRays(rays, &surface);
  int both = 0, disagree = 0;
  double depth_gap = 0, normal_gap = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const bool a = composited[i].opacity >= 0.5f, b = cast[i].opacity >= 0.5f;
    if (a != b) ++disagree;
    if (!(a && b)) continue;
    ++both;
    depth_gap += std::abs(composited[i].depth - cast[i].depth);
    normal_gap +=
        std::acos(std::clamp(composited[i].normal.dot(cast[i].normal), -1.0f, 1.0f)) * 180 / M_PI;
  }
  ASSERT_GT(both, 0);
  const Errors windowed = Measure(with_bse, dataset, dir_->path(), &surface);
  std::printf("windowed: depth error %.4f, normal error %.2f°\n", windowed.depth,
              windowed.normal_deg);
  std::printf(
      "windowed vs whole-ray compositing: %d pixels, %d disagree on a hit, depth %.4f, "
      "normal %.2f°\n",
      both, disagree, depth_gap / both, normal_gap / both);
  EXPECT_LT(disagree, 0.02 * rays.size());
  // Within the window's leak: 0.04 steps and 0.01° (a fixed window of 6 steps either side,
  // before the window was sized by s and the crossing angle and a ray that entered it with
  // light already lost went round again: 0.25 steps and 0.57°).
  EXPECT_LT(depth_gap / both, 0.1 * with_bse.march_step());
  EXPECT_LT(normal_gap / both, 0.1);

  // The view maps' rays cast onto the surface: the pixels compositing finds a hit, each at
  // the field's zero crossing (one Newton step from the mesh's hit) with the field's normal.
  const auto onto = with_bse.CastRays(rays, surface);
  int cast_disagree = 0;
  std::vector<float> points;
  std::vector<Eigen::Vector3f> normals;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const bool a = composited[i].opacity >= 0.5f, b = onto[i].opacity >= 0.5f;
    if (a != b) ++cast_disagree;
    if (!b) continue;
    const Eigen::Vector3f x = rays[i].At(onto[i].depth).cast<float>();
    points.insert(points.end(), x.data(), x.data() + 3);
    normals.push_back(onto[i].normal);
  }
  ASSERT_FALSE(normals.empty());
  std::vector<float> f(normals.size()), g(3 * normals.size());
  with_bse.field().ForwardWithGradient(points.data(), normals.size(), f.data(), g.data(), scratch);
  double off_surface = 0, normal_turn = 0;
  for (std::size_t k = 0; k < normals.size(); ++k) {
    const Eigen::Map<const Eigen::Vector3f> gradient(g.data() + 3 * k);
    off_surface += std::abs(f[k]) / gradient.norm();
    normal_turn +=
        std::acos(std::clamp(gradient.normalized().dot(normals[k]), -1.0f, 1.0f)) * 180 / M_PI;
  }
  off_surface /= normals.size();
  normal_turn /= normals.size();
  const Errors cast_errors = Measure(with_bse, dataset, dir_->path(), &surface, true);
  std::printf(
      "cast: depth error %.4f, normal error %.2f°; %d disagree with compositing on a hit; "
      "|f|/|∇f| %.2g steps, normal %.3f° from the field's there; s %.1f, step %.4f\n",
      cast_errors.depth, cast_errors.normal_deg, cast_disagree, off_surface / with_bse.march_step(),
      normal_turn, with_bse.s(), with_bse.march_step());
  EXPECT_LT(cast_disagree, 0.02 * rays.size());
  EXPECT_LT(off_surface, 0.1 * with_bse.march_step());
  // This short run's field is still blurry (s·Δ < 2π/√3): the view maps composite it.
  EXPECT_FALSE(with_bse.SharpAtTheStep());
}

}  // namespace
}  // namespace semfield

namespace semfield {
namespace {

// The small pollen grain from 9 views (tilts −20°…20° in 10° steps about both axes): its cast
// shadows are what the adaptive mask alone lets into L_BSE.
class SmallPollenGrain : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    std::vector<ViewTilt> views = {{TiltAxis::kNone, 0}};
    for (TiltAxis axis : {TiltAxis::kX, TiltAxis::kY})
      for (double tilt : {-20.0, -10.0, 10.0, 20.0}) views.push_back({axis, tilt});
    testing::SimulateSmallPollen(dir_->path(), views);
  }
  static void TearDownTestSuite() { delete dir_; }
  static testing::TempDir* dir_;
};
testing::TempDir* SmallPollenGrain::dir_ = nullptr;

// With the shadows the coarse depth predicts left out of L_BSE, the particle class's defaults
// give better normals and depth than the same run without the prediction, whose BSE term
// bends the surface into the shadows; without the solid prior, the space no view sees is
// carved out of the grain. (600 steps: at this size the particle class's depth weight of 0.1
// needs them to settle.)
TEST_F(SmallPollenGrain, PredictedShadowsAndTheSolidPriorKeepTheGrainWhole) {
  const Dataset dataset = ReadDataset(dir_->path());
  TrainingOptions options = SmallOptions(600);
  options.rays.target_samples = 8192;
  options.solid_prior.points = 2048;
  auto trained = [&](const TrainingOptions& o) {
    auto model = std::make_unique<Model>(dataset, o);
    Train(*model, o);
    return model;
  };
  const std::unique_ptr<Model> defaults = trained(options);
  options.predicted_shadows.enabled = false;
  const std::unique_ptr<Model> adaptive_only = trained(options);
  options.predicted_shadows.enabled = true;
  options.solid_prior.enabled = false;
  const std::unique_ptr<Model> no_prior = trained(options);
  const Errors with = Measure(*defaults, dataset, dir_->path());
  const Errors without_prediction = Measure(*adaptive_only, dataset, dir_->path());
  const Errors without_prior = Measure(*no_prior, dataset, dir_->path());
  std::printf(
      "depth error (training units): coarse %.4f, defaults %.4f, without prediction %.4f, "
      "without the prior %.4f; normal error: %.2f°, %.2f°, %.2f°\n",
      with.coarse_depth, with.depth, without_prediction.depth, without_prior.depth, with.normal_deg,
      without_prediction.normal_deg, without_prior.normal_deg);
  EXPECT_LT(with.normal_deg, without_prediction.normal_deg - 1);
  EXPECT_LT(with.depth, without_prediction.depth);
  EXPECT_LT(with.depth, 0.8 * without_prior.depth);

  // The grain's lower half, which no view of ±20° sees: inside a ball of 0.8 of its 20 µm
  // radius about its centre (0, 0, 17 µm), the field stays solid with the prior.
  auto empty_fraction = [&](const Model& model) {
    std::vector<float> points;
    for (double x = -16; x <= 16; x += 2)
      for (double y = -16; y <= 16; y += 2)
        for (double z = 1; z < 17; z += 2) {
          const Eigen::Vector3d p(x, y, z);
          if ((p - Eigen::Vector3d(0, 0, 17)).norm() > 16) continue;
          const Eigen::Vector3d q = model.scene().frame.ToTraining(p);
          points.insert(points.end(), {float(q.x()), float(q.y()), float(q.z())});
        }
    std::vector<float> sdf(points.size() / 3);
    model.Sdf()(points.data(), sdf.size(), sdf.data());
    return std::count_if(sdf.begin(), sdf.end(), [](float f) { return f > 0; }) /
           static_cast<double>(sdf.size());
  };
  const double empty_with = empty_fraction(*defaults), empty_without = empty_fraction(*no_prior);
  std::printf("hidden interior left empty: %.1f %% with the solid prior, %.1f %% without\n",
              100 * empty_with, 100 * empty_without);
  EXPECT_LT(empty_with, 0.5 * empty_without);
}

}  // namespace
}  // namespace semfield
