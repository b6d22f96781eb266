#include "semfield/train/trainer.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "semfield/core/counter_random.h"
#include "semfield/core/error.h"
#include "semfield/core/stopwatch.h"
#include "semfield/io/atomic_file.h"
#include "semfield/render/compositing.h"
#include "semfield/render/ray_marcher.h"
#include "semfield/train/losses.h"
#include "semfield/train/settings_table.h"

namespace semfield {
namespace {

// Per-step streams derived from (seed, step, purpose), so a resumed run draws exactly what
// the uninterrupted one did.
enum StreamPurpose { kRayPick = 0, kJitter = 1, kOccupancy = 2, kSolidPrior = 3 };
std::uint64_t StreamSeed(std::uint64_t seed, int step, StreamPurpose purpose) {
  return counter_random::Hash(seed, static_cast<std::uint64_t>(step), purpose);
}

constexpr char kStateFile[] = "state.json";
constexpr char kParamsFile[] = "params.bin";
// 2: occupancy inside marks; 3: the dataset's fingerprint and the state's settings.
constexpr char kCheckpointFormat[] = "semfield-checkpoint/3";

struct CheckpointState {
  int step = 0;
  std::int64_t adam_step = 0;
  double ray_budget = 0;
  std::size_t occupancy_cells = 0;
  DatasetFingerprint dataset;
  std::map<std::string, std::string> settings;
};

// A checkpoint's state.json, checked against the run that loads it: every difference of
// dataset or settings at once (InputError naming the file).
CheckpointState ReadCheckpointState(const std::filesystem::path& folder,
                                    const TrainingOptions& run_options,
                                    const LossWeights& run_weights,
                                    const DatasetFingerprint& fingerprint, const Model& model) {
  const auto state_path = folder / kStateFile;
  CheckpointState state;
  try {
    std::ifstream in(state_path);
    if (!in) ThrowFileError(state_path, "missing (not a checkpoint folder)");
    const nlohmann::json json = nlohmann::json::parse(in);
    if (json.at("format") != kCheckpointFormat)
      ThrowFileError(state_path, "format is not " + std::string(kCheckpointFormat) +
                                     " (written by another version of semfield)");
    state = {json.at("step").get<int>(),
             json.at("adam_step").get<std::int64_t>(),
             json.at("ray_budget").get<double>(),
             json.at("occupancy_cells").get<std::size_t>(),
             DatasetFingerprint::FromJson(json.at("dataset")),
             json.at("settings").get<std::map<std::string, std::string>>()};
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {  // nlohmann's errors and the fingerprint's std::stoull
    ThrowFileError(state_path, std::string("corrupt: ") + e.what());
  }
  if (state.step < 0) ThrowFileError(state_path, "corrupt: negative step");
  // Everything that makes this run another than the checkpoint's, at once.
  std::vector<std::string> differences =
      state.dataset.Differences(fingerprint, "the checkpoint", "this dataset");
  if (!differences.empty()) differences.front() = "the dataset: " + differences.front();
  TrainingOptions options = run_options;
  LossWeights weights = run_weights;
  SettingsTable table;
  AddTrainingSettings(table, options, weights);
  for (const auto& [key, row] : table.rows()) {
    if (!row.in_checkpoint) continue;
    const std::string value = row.get();
    const auto it = state.settings.find(key);
    std::string was = "unset";
    if (it != state.settings.end())
      was = it->second;
    else if (row.before_recorded)
      was = *row.before_recorded;
    if (was != value)
      differences.push_back(key + " " + was + " in the checkpoint, " + value + " now");
  }
  if (state.step > run_options.steps)
    differences.push_back("train.steps " + std::to_string(run_options.steps) + " is below the " +
                          std::to_string(state.step) + " steps done");
  if (!differences.empty()) {
    std::string list;
    for (const std::string& d : differences) list += (list.empty() ? "" : "; ") + d;
    ThrowFileError(state_path, "belongs to another run: " + list +
                                   " (resume needs the same dataset and settings; only "
                                   "train.steps may grow)");
  }
  if (state.occupancy_cells != model.occupancy().CellCount())
    ThrowFileError(folder / "occupancy.bin", "does not match the occupancy grid's size");
  return state;
}

}  // namespace

StepPhases& StepPhases::operator+=(const StepPhases& o) {
  occupancy += o.occupancy;
  rays += o.rays;
  march += o.march;
  field += o.field;
  losses += o.losses;
  field_backward += o.field_backward;
  optimiser += o.optimiser;
  return *this;
}

// The step's rays and what the dataset says about their pixels.
struct Trainer::RayBatch {
  std::vector<Ray> rays;
  std::vector<int> view, pixel;          // pixel: row · width + col
  std::vector<float> depth, confidence;  // coarse depth target (NaN: none) and its confidence
  int size() const { return static_cast<int>(rays.size()); }
  void KeepFirst(int n) {
    for (auto* v : {&view, &pixel}) v->resize(n);
    for (auto* v : {&depth, &confidence}) v->resize(n);
    rays.resize(n);
  }
};

// The rays rendered: their samples, the field there, and the composited depth and normal.
struct Trainer::RenderedBatch {
  RaySampleBatch samples;
  std::vector<float> solid_points;   // the solid prior's points (xyz), after the rays' samples
  std::vector<float> sdf, gradient;  // per sample, then per solid point; gradient 3 each
  std::vector<float> depth;          // per ray
  std::vector<Eigen::Vector3d> normal;

  RaySamplesView<float> Ray(int r) const {
    const std::int64_t b = samples.ray_begin[r];
    return {sdf.data() + b, gradient.data() + 3 * b, samples.t.data() + b, samples.step.data() + b,
            static_cast<int>(samples.ray_begin[r + 1] - b)};
  }
};

// λ-weighted derivatives of L with respect to the rendered quantities and the samples.
struct Trainer::LossGradients {
  std::vector<float> depth, normal;            // per ray (normal: 3 per ray)
  std::vector<float> sdf_direct, grad_direct;  // per sample, from the sample terms
  BseParameters bse;                           // ∂L/∂Φ
};

MemoryEstimate EstimateTrainingMemory(const TrainingOptions& options, const Dataset& dataset) {
  options.Check();
  MemoryEstimate estimate;
  const SdfField::Size field = SdfField::SizeOf(options.field);
  // Values, gradients, two Adam moments and the checkpoint writer's copy; a flag per row.
  estimate.Add("field.log2_table_size",
               "hash-grid tables, gradients and Adam moments (with field.levels, field.features)",
               5.0 * sizeof(float) * field.parameters + field.table_rows);
  const double cells = std::pow(static_cast<double>(options.occupancy.resolution), 3);
  // Per cell: the alpha average and two marks, and an update's point and value.
  estimate.Add("occupancy.resolution", "occupancy grid", cells * (sizeof(float) + 2 + 16));
  const double longest_ray = options.LongestRaySamples(MarchStep(options, dataset));
  const double samples = kMostSamplesPerTarget * static_cast<double>(options.rays.target_samples) +
                         longest_ray +
                         (options.solid_prior.enabled ? options.solid_prior.points : 0);
  // Per sample: the batch's encoding, t, Δ and position (5 floats), f and ∇f, their direct
  // loss gradients and the back-propagated ones (3 × 4 floats).
  estimate.Add("render.target_samples", "one step's samples: field encodings and gradients",
               samples * (field.training_bytes_per_point + 17 * sizeof(float)));
  // Before the cap, each ray's samples are marched into its own buffers (t and Δ, grown by
  // doubling); per ray, the batch's ray, pixel, targets and rendered values.
  estimate.Add("render.max_rays", "one step's rays as marched",
               options.rays.max_rays * (longest_ray * 2 * sizeof(float) * 1.5 + 256.0));
  const double pixels = static_cast<double>(dataset.Width()) * dataset.Height();
  double per_pixel = 2 * sizeof(float);  // depth and confidence
  if (!dataset.views.empty() && dataset.views.front().HasBse()) {
    per_pixel += dataset.SegmentCount() * sizeof(float);
    if (options.gradient_mode == GradientMode::kSingleView) per_pixel += 3 * sizeof(float);
  }
  estimate.Add("", "the dataset's " + std::to_string(dataset.views.size()) + " training views",
               static_cast<double>(dataset.views.size()) * pixels * per_pixel);
  return estimate;
}

Trainer::Trainer(Model& model, const TrainingOptions& options)
    : model_(model),
      options_(options),
      march_{.step = model.march_step(), .stratified = options.march.stratified},
      weights_(options.WeightsFor(model.dataset().manifest.specimen)),
      adam_(AdamOptions{.lazy_rows = options.lazy_adam}),
      budget_(options.rays),
      dataset_fingerprint_(DatasetFingerprint::Of(model.dataset())) {
  options_.Check();
  weights_.Check("loss.");
  options_.schedule.total_steps = options_.steps;
}

void Trainer::UpdateOccupancy() {
  std::mt19937_64 rng(StreamSeed(options_.seed, step(), kOccupancy));
  model_.occupancy().Update(model_.Sdf(occupancy_scratch_), model_.s(), march_.step, rng,
                            step() < options_.occupancy.warmup_steps);
}

// View and pixel uniformly at random (SPEC §5).
Trainer::RayBatch Trainer::SampleRays() const {
  const TrainingScene& scene = model_.scene();
  const int R = budget_.rays();
  std::mt19937_64 rng(StreamSeed(options_.seed, step(), kRayPick));
  std::uniform_int_distribution<int> pick_view(0, static_cast<int>(scene.views.size()) - 1);
  std::uniform_int_distribution<int> pick_col(0, scene.width - 1), pick_row(0, scene.height - 1);
  RayBatch batch;
  batch.rays.resize(R);
  batch.view.resize(R);
  batch.pixel.resize(R);
  batch.depth.resize(R);
  batch.confidence.resize(R);
  for (int r = 0; r < R; ++r) {
    const int v = pick_view(rng), col = pick_col(rng), row = pick_row(rng);
    batch.view[r] = v;
    batch.pixel[r] = row * scene.width + col;
  }
  // In parallel: the targets' reads are cache misses, one view's maps after another's.
#pragma omp parallel for schedule(static)
  for (int r = 0; r < R; ++r) {
    const int v = batch.view[r], col = batch.pixel[r] % scene.width,
              row = batch.pixel[r] / scene.width;
    batch.rays[r] = scene.PixelRay(v, col, row);
    batch.depth[r] = scene.views[v].depth(row, col);
    batch.confidence[r] = scene.views[v].confidence(row, col);
  }
  return batch;
}

void Trainer::Render(RayBatch& rays, RenderedBatch& out, StepPhases& phases) {
  Stopwatch clock;
  MarchRays(rays.rays, model_.scene().training_box, &model_.occupancy(), march_,
            StreamSeed(options_.seed, step(), kJitter), out.samples);
  const std::int64_t most = kMostSamplesPerTarget * options_.rays.target_samples;
  if (static_cast<std::int64_t>(out.samples.SampleCount()) > most) {
    const auto& begin = out.samples.ray_begin;
    const int kept =
        std::max<int>(1, static_cast<int>(std::upper_bound(begin.begin() + 1, begin.end(), most) -
                                          (begin.begin() + 1)));
    rays.KeepFirst(kept);
    out.samples.KeepFirstRays(kept);
  }
  // The solid points go through the field with the samples (one batch, one backward pass);
  // the eikonal and sparsity terms see them as they see samples.
  std::vector<float> positions;
  const float* points = out.samples.position.data();
  if (!out.solid_points.empty()) {
    positions = out.samples.position;
    positions.insert(positions.end(), out.solid_points.begin(), out.solid_points.end());
    points = positions.data();
  }
  const std::size_t N = out.samples.SampleCount() + out.solid_points.size() / 3;
  out.sdf.resize(N);
  out.gradient.resize(3 * N);
  phases.march += clock.Lap();
  model_.field().ForwardForTraining(points, N, out.sdf.data(), out.gradient.data(), field_batch_);
  phases.field += clock.Lap();
  const int R = rays.size();
  const NeusSettings neus = model_.neus(), depth_neus = DepthNeus();
  const bool depth_apart = depth_neus.s != neus.s;
  out.depth.resize(R);
  out.normal.resize(R);
#pragma omp parallel for schedule(dynamic, 16)
  for (int r = 0; r < R; ++r) {
    const Eigen::Vector3f direction = rays.rays[r].direction.cast<float>();
    const auto c = CompositeRay<float>(out.Ray(r), direction, neus);
    out.depth[r] =
        depth_apart ? CompositeRay<float>(out.Ray(r), direction, depth_neus).depth : c.depth;
    out.normal[r] = c.Normal().cast<double>();
  }
  phases.losses += clock.Lap();
}

NeusSettings Trainer::DepthNeus() const {
  NeusSettings neus = model_.neus();
  if (options_.depth_max_s_times_step > 0)
    neus.s = std::min(neus.s, options_.depth_max_s_times_step / model_.march_step());
  return neus;
}

Trainer::LossGradients Trainer::ComputeLosses(const RayBatch& rays, const RenderedBatch& rendered,
                                              StepStats& stats) const {
  const TrainingScene& scene = model_.scene();
  const int R = rays.size();
  const std::size_t N = rendered.sdf.size();
  const int K = model_.bse_model().SegmentCount();
  LossGradients g;
  g.depth.assign(R, 0.0f);
  g.normal.assign(3 * static_cast<std::size_t>(R), 0.0f);
  g.sdf_direct.assign(N, 0.0f);
  g.grad_direct.assign(3 * N, 0.0f);
  g.bse = BseParameters::Initial(K);
  g.bse.c.assign(K, 0.0);
  std::vector<float> sampled_targets;
  std::span<const float> depth_targets = rays.depth;
  if (options_.depth_mean_over_sampled_rays) {
    sampled_targets = rays.depth;
    for (int r = 0; r < R; ++r)
      if (rendered.samples.ray_begin[r + 1] == rendered.samples.ray_begin[r])
        sampled_targets[r] = NAN;
    depth_targets = sampled_targets;
  }
  std::vector<float> confidence(R);
  DepthConfidences(options_.depth_confidence, rays.confidence, rays.depth, rendered.depth,
                   rendered.normal, rays.rays, confidence);
  stats.depth = DepthLoss(rendered.depth, depth_targets, confidence, weights_.depth, g.depth);
  stats.eikonal = EikonalLoss(rendered.gradient, weights_.eikonal, g.grad_direct);
  stats.sparse = SparsityLoss(rendered.sdf, weights_.sparse, g.sdf_direct);
  const std::size_t first_solid = rendered.samples.SampleCount();
  stats.solid = SolidPriorLoss(rendered.sdf.data() + first_solid, N - first_solid,
                               options_.solid_prior.weight, g.sdf_direct.data() + first_solid);
  if (step() >= options_.bse_start_step && weights_.bse > 0) {
    std::vector<int> bse_rays;
    for (int r = 0; r < R; ++r)
      if (scene.views[rays.view[r]].HasBse()) bse_rays.push_back(r);
    if (options_.gradient_mode == GradientMode::kSingleView) {
      std::vector<Eigen::Vector3d> normals;
      std::vector<float> targets, d_target_normal(3 * bse_rays.size());
      for (int r : bse_rays) {
        normals.push_back(rendered.normal[r]);
        const float* t = scene.views[rays.view[r]].normal_target.data() + 3 * rays.pixel[r];
        targets.insert(targets.end(), t, t + 3);
      }
      stats.normal = NormalTargetLoss(normals, targets, weights_.bse, d_target_normal);
      stats.bse = stats.normal;
      for (std::size_t j = 0; j < bse_rays.size(); ++j)
        for (int k = 0; k < 3; ++k) g.normal[3 * bse_rays[j] + k] = d_target_normal[3 * j + k];
    } else {
      // Gathered in parallel: each segment's pixel is a cache miss in an image of its own.
      std::vector<float> observed(bse_rays.size() * K);
      std::vector<BseRay> inputs(bse_rays.size());
#pragma omp parallel for schedule(static)
      for (std::size_t j = 0; j < bse_rays.size(); ++j) {
        const int r = bse_rays[j];
        const TrainingView& view = scene.views[rays.view[r]];
        for (int i = 0; i < K; ++i) observed[j * K + i] = view.segments[i].data()[rays.pixel[r]];
        const int pixel = rays.pixel[r];
        inputs[j] = {rendered.normal[r], &view.camera->R(), observed.data() + j * K,
                     view.predicted_shadow.At(pixel % scene.width, pixel / scene.width)};
      }
      BseLossOptions bse_options;
      bse_options.shadow_mask = options_.shadow_mask && step() >= options_.shadow_mask_start_step;
      bse_options.shadow_alpha = weights_.shadow_alpha;
      bse_options.signed_d = options_.shadow_mask_signed_d;
      bse_options.simplified = options_.gradient_mode == GradientMode::kSimplified;
      const BseParameters params = model_.bse_parameters();
      std::vector<float> d_bse_normal(3 * bse_rays.size());
      const BseLossResult result = BseLoss(inputs, model_.bse_model(), params, bse_options,
                                           weights_.bse, d_bse_normal, g.bse);
      stats.bse = result.loss;
      stats.bse_kept_fraction = result.total ? static_cast<double>(result.kept) / result.total : 0;
      for (std::size_t j = 0; j < bse_rays.size(); ++j)
        for (int k = 0; k < 3; ++k) g.normal[3 * bse_rays[j] + k] = d_bse_normal[3 * j + k];
      if (weights_.reg > 0) stats.reg = BseRegularizer(params, weights_.reg, g.bse);
    }
  }
  stats.loss = weights_.depth * stats.depth + weights_.eikonal * stats.eikonal +
               weights_.sparse * stats.sparse + weights_.bse * stats.bse +
               weights_.reg * stats.reg + options_.solid_prior.weight * stats.solid;
  return g;
}

// The renderer per ray, then the field once for all samples; s and Φ; one AdamW step.
void Trainer::Backward(const RayBatch& rays, RenderedBatch& rendered, const LossGradients& losses,
                       StepPhases& phases) {
  Stopwatch clock;
  const int R = rays.size();
  const std::size_t N = rendered.sdf.size();
  const NeusSettings neus = model_.neus(), depth_neus = DepthNeus();
  const bool depth_apart = depth_neus.s != neus.s;
  std::vector<float> d_sdf(N), d_grad(3 * N);
  double d_s = 0;
#pragma omp parallel for schedule(dynamic, 16) reduction(+ : d_s)
  for (int r = 0; r < R; ++r) {
    const std::int64_t b = rendered.samples.ray_begin[r];
    const Eigen::Vector3f direction = rays.rays[r].direction.cast<float>();
    const Eigen::Vector3f dn(losses.normal[3 * r], losses.normal[3 * r + 1],
                             losses.normal[3 * r + 2]);
    double ray_ds = 0;
    CompositeRayBackward<float>(rendered.Ray(r), direction, neus,
                                depth_apart ? 0.0f : losses.depth[r], dn, 0.0f, d_sdf.data() + b,
                                d_grad.data() + 3 * b, &ray_ds);
    d_s += ray_ds;
    if (depth_apart && losses.depth[r] != 0) {
      // L_depth's own pass, at its bounded s (a constant there: s learns from L_BSE alone).
      const int n = rendered.Ray(r).count;
      thread_local std::vector<float> sdf_part, grad_part;
      sdf_part.resize(n);
      grad_part.resize(3 * static_cast<std::size_t>(n));
      double unused = 0;
      CompositeRayBackward<float>(rendered.Ray(r), direction, depth_neus, losses.depth[r],
                                  Eigen::Vector3f::Zero(), 0.0f, sdf_part.data(), grad_part.data(),
                                  &unused);
      for (int k = 0; k < n; ++k) d_sdf[b + k] += sdf_part[k];
      for (int k = 0; k < 3 * n; ++k) d_grad[3 * b + k] += grad_part[k];
    }
  }
  for (std::size_t i = 0; i < N; ++i) d_sdf[i] += losses.sdf_direct[i];
  for (std::size_t i = 0; i < 3 * N; ++i) d_grad[i] += losses.grad_direct[i];
  phases.losses += clock.Lap();
  model_.field().Backward(field_batch_, d_sdf.data(), d_grad.data());
  phases.field_backward += clock.Lap();
  ParameterStore& store = model_.parameters();
  store.gradients(model_.variance_group())[0] +=
      static_cast<float>(d_s * 10.0 * neus.s);  // s = e^{10v}
  const bool bse_on = step() >= options_.bse_start_step;
  if (bse_on) model_.AddBseGradient(losses.bse);
  // The optimiser multiplies every group's rate by the global factor; a restart divides out
  // the factor the schedule had reached when L_BSE entered.
  const double bse_rate =
      options_.bse_lr_restart
          ? options_.bse_learning_rate / options_.schedule.Factor(options_.bse_start_step)
          : options_.bse_learning_rate;
  store.set_learning_rate(model_.bse_group(), bse_on ? bse_rate : 0.0);
  adam_.Step(store, options_.schedule.Factor(step()));
  phases.optimiser += clock.Lap();
}

StepStats Trainer::Step() {
  const Stopwatch start;
  StepStats stats;
  Stopwatch clock;
  if (step() % options_.occupancy.update_interval == 0) UpdateOccupancy();
  stats.phases.occupancy = clock.Lap();
  stats.step = step();
  stats.s = model_.s();
  RayBatch rays = SampleRays();
  RenderedBatch rendered;
  if (options_.solid_prior.enabled && options_.solid_prior.weight > 0)
    rendered.solid_points = DrawSolidPoints(model_.scene(), options_.solid_prior,
                                            StreamSeed(options_.seed, step(), kSolidPrior));
  stats.phases.rays = clock.Lap();
  Render(rays, rendered, stats.phases);
  clock.Lap();
  const LossGradients losses = ComputeLosses(rays, rendered, stats);
  stats.phases.losses += clock.Lap();
  Backward(rays, rendered, losses, stats.phases);
  const std::size_t N = rendered.samples.SampleCount();
  budget_.Update(static_cast<std::int64_t>(N));

  stats.rays = rays.size();
  stats.samples = static_cast<std::int64_t>(N);
  stats.lr_factor = options_.schedule.Factor(step());
  stats.occupied_fraction = model_.occupancy().OccupiedFraction();
  stats.seconds = start.Seconds();
  model_.set_step(step() + 1);
  return stats;
}

void Trainer::SaveCheckpoint(const std::filesystem::path& folder) const {
  model_.Save(folder, &adam_);
  nlohmann::json state = {{"format", kCheckpointFormat},
                          {"step", step()},
                          {"adam_step", adam_.step_count()},
                          {"ray_budget", budget_.state()},
                          {"occupancy_cells", model_.occupancy().CellCount()},
                          {"steps", options_.steps},
                          {"seed", options_.seed},
                          {"dataset", dataset_fingerprint_.ToJson()},
                          {"settings", options_.StateSettings(weights_)}};
  WriteTextAtomically(folder / kStateFile, state.dump(2) + "\n");
}

std::optional<int> Trainer::CheckpointStep(const std::filesystem::path& folder) {
  std::ifstream in(folder / kStateFile);
  if (!in) return std::nullopt;
  try {
    const nlohmann::json json = nlohmann::json::parse(in);
    if (json.at("format") != kCheckpointFormat) return std::nullopt;
    return json.at("step").get<int>();
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

void Trainer::LoadCheckpoint(const std::filesystem::path& folder) {
  const CheckpointState state =
      ReadCheckpointState(folder, options_, weights_, dataset_fingerprint_, model_);
  AdamW adam = adam_;
  model_.Load(folder, &adam);
  if (adam.step_count() != state.adam_step)
    ThrowFileError(folder / kParamsFile, "belongs to another step than state.json");
  adam_ = std::move(adam);
  model_.set_step(state.step);
  // At step 0 the grid has not been updated yet: its cells start occupied.
  if (state.step > 0) model_.occupancy().RefreshBits();
  budget_.set_state(state.ray_budget);
}

int LoadTrainedModel(const std::filesystem::path& folder, const TrainingOptions& options,
                     Model& model) {
  const CheckpointState state =
      ReadCheckpointState(folder, options, options.WeightsFor(model.dataset().manifest.specimen),
                          DatasetFingerprint::Of(model.dataset()), model);
  model.Load(folder);  // the AdamW moments in params.bin are skipped
  model.set_step(state.step);
  if (state.step > 0) model.occupancy().RefreshBits();
  return state.step;
}

}  // namespace semfield
