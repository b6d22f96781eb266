#include "semfield/train/trainer.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "semfield/core/counter_random.h"
#include "semfield/core/error.h"
#include "semfield/field/parameter_file.h"
#include "semfield/io/atomic_file.h"
#include "semfield/render/compositing.h"
#include "semfield/render/ray_marcher.h"
#include "semfield/train/losses.h"

namespace semfield {
namespace {

// Per-step streams derived from (seed, step, purpose), so a resumed run draws exactly what
// the uninterrupted one did.
std::uint64_t StreamSeed(std::uint64_t seed, int step, int purpose) {
  return counter_random::Hash(seed, static_cast<std::uint64_t>(step), purpose);
}

// Φ is stored flat as [c (K), d (K), e (K), p₁..p₄].
void UnpackBse(std::span<const float> flat, int K, BseParameters& p) {
  p.c.assign(flat.begin(), flat.begin() + K);
  p.d.assign(flat.begin() + K, flat.begin() + 2 * K);
  p.e.assign(flat.begin() + 2 * K, flat.begin() + 3 * K);
  for (int k = 0; k < 4; ++k) p.p[k] = flat[3 * K + k];
}
void PackBseGradient(const BseParameters& g, int K, std::span<float> flat) {
  for (int i = 0; i < K; ++i) {
    flat[i] += static_cast<float>(g.c[i]);
    flat[K + i] += static_cast<float>(g.d[i]);
    flat[2 * K + i] += static_cast<float>(g.e[i]);
  }
  for (int k = 0; k < 4; ++k) flat[3 * K + k] += static_cast<float>(g.p[k]);
}

constexpr char kStateFile[] = "state.json";
constexpr char kParamsFile[] = "params.bin";
constexpr char kOccupancyFile[] = "occupancy.bin";
constexpr char kCheckpointFormat[] = "semfield-checkpoint/2";  // 2: occupancy inside marks

}  // namespace

Trainer::Trainer(const Dataset& dataset, const ReconstructionOptions& options)
    : dataset_(dataset),
      options_(options),
      weights_(options.weights.value_or(LossWeights::For(dataset.manifest.specimen))),
      scene_(PrepareTrainingScene(dataset, DatasetSceneBox(dataset, options.scene_box),
                                  options.training_half_extent,
                                  options.gradient_mode == GradientMode::kSingleView)),
      adam_(AdamOptions{.lazy_rows = options.lazy_adam}),
      occupancy_(scene_.training_box, options.occupancy),
      budget_(options.rays),
      bse_model_(dataset.manifest.segment_azimuths_deg) {
  options_.Check();
  options_.schedule.total_steps = options_.steps;
  field_ = std::make_unique<SdfField>(options_.field, scene_.training_box, store_);
  variance_group_ = store_.AddGroup("variance", 1, {options_.s_learning_rate, 0.0, 0});
  store_.values(variance_group_)[0] = static_cast<float>(options_.initial_variance);
  const int K = dataset.SegmentCount();
  // Physical parameters get no weight decay: shrinking a detector gain towards 0 has no
  // meaning. The learning rate stays 0 until the BSE warm-up ends.
  bse_group_ = store_.AddGroup("bse", 3 * K + 4, {0.0, 0.0, 0});
  const BseParameters initial = BseParameters::Initial(K);
  auto flat = store_.values(bse_group_);
  for (int i = 0; i < K; ++i) flat[i] = static_cast<float>(initial.c[i]);
}

Trainer::~Trainer() = default;

BseParameters Trainer::bse_parameters() const {
  BseParameters p = BseParameters::Initial(dataset_.SegmentCount());
  UnpackBse(store_.values(bse_group_), dataset_.SegmentCount(), p);
  return p;
}

double Trainer::s() const { return std::exp(10.0 * store_.values(variance_group_)[0]); }

void Trainer::UpdateOccupancy() {
  std::mt19937_64 rng(StreamSeed(options_.seed, step_, 2));
  occupancy_.Update([&](const float* p, std::size_t n, float* f) { field_->Forward(p, n, f); }, s(),
                    options_.march.step, rng, step_ < options_.occupancy.warmup_steps);
}

StepStats Trainer::Step() {
  const auto start = std::chrono::steady_clock::now();
  if (step_ % options_.occupancy.update_interval == 0) UpdateOccupancy();
  StepStats stats;
  stats.step = step_;
  const int K = dataset_.SegmentCount();
  const bool bse_on = step_ >= options_.bse_start_step;
  const double s_value = s();
  const NeusSettings neus{s_value, options_.anneal.Ratio(step_)};

  // Rays: view and pixel uniformly at random (SPEC §5).
  const int R = budget_.rays();
  std::mt19937_64 rng(StreamSeed(options_.seed, step_, 0));
  std::uniform_int_distribution<int> pick_view(0, static_cast<int>(scene_.views.size()) - 1);
  std::uniform_int_distribution<int> pick_col(0, scene_.width - 1), pick_row(0, scene_.height - 1);
  std::vector<Ray> rays(R);
  std::vector<int> ray_view(R), ray_pixel(R);
  std::vector<float> target(R), confidence(R);
  for (int r = 0; r < R; ++r) {
    const int v = pick_view(rng), col = pick_col(rng), row = pick_row(rng);
    rays[r] = scene_.PixelRay(v, col, row);
    ray_view[r] = v;
    ray_pixel[r] = row * scene_.width + col;
    target[r] = scene_.views[v].depth(row, col);
    confidence[r] = scene_.views[v].confidence(row, col);
  }
  RaySampleBatch batch;
  MarchRays(rays, scene_.training_box, &occupancy_, options_.march,
            StreamSeed(options_.seed, step_, 1), batch);
  const std::size_t N = batch.SampleCount();
  std::vector<float> sdf(N), gradient(3 * N);
  // Keeps the batch's encoding, so that Backward below fetches no table entry again.
  field_->ForwardForTraining(batch.position.data(), N, sdf.data(), gradient.data());

  auto samples_of = [&](int r) {
    const std::int64_t b = batch.ray_begin[r];
    return RaySamplesView<float>{sdf.data() + b, gradient.data() + 3 * b, batch.t.data() + b,
                                 batch.step.data() + b,
                                 static_cast<int>(batch.ray_begin[r + 1] - b)};
  };
  std::vector<float> depth(R);
  std::vector<Eigen::Vector3d> normal(R);
#pragma omp parallel for schedule(dynamic, 16)
  for (int r = 0; r < R; ++r) {
    const auto c = CompositeRay<float>(samples_of(r), rays[r].direction.cast<float>(), neus);
    depth[r] = c.depth;
    normal[r] = c.Normal().cast<double>();
  }

  // Losses and their gradients with respect to the rendered quantities and the samples.
  std::vector<float> d_depth(R, 0.0f), d_normal(3 * static_cast<std::size_t>(R), 0.0f);
  std::vector<float> d_sdf_direct(N, 0.0f), d_grad_direct(3 * N, 0.0f);
  stats.depth = DepthLoss(depth, target, confidence, weights_.depth, d_depth);
  stats.eikonal = EikonalLoss(gradient, weights_.eikonal, d_grad_direct);
  stats.sparse = SparsityLoss(sdf, weights_.sparse, d_sdf_direct);
  BseParameters bse_params = bse_parameters();
  BseParameters d_bse = BseParameters::Initial(K);
  d_bse.c.assign(K, 0.0);
  if (bse_on && weights_.bse > 0) {
    std::vector<int> bse_rays;
    for (int r = 0; r < R; ++r)
      if (scene_.views[ray_view[r]].HasBse()) bse_rays.push_back(r);
    if (options_.gradient_mode == GradientMode::kSingleView) {
      // L1 between rendered and target normal (SPEC §6 single-view ablation).
      std::int64_t used = 0;
      for (int r : bse_rays)
        used += !std::isnan(scene_.views[ray_view[r]].normal_target[3 * ray_pixel[r]]);
      for (int r : bse_rays) {
        const float* t = scene_.views[ray_view[r]].normal_target.data() + 3 * ray_pixel[r];
        if (std::isnan(t[0])) continue;
        for (int k = 0; k < 3; ++k) {
          const double diff = normal[r][k] - t[k];
          stats.normal += std::abs(diff) / used;
          d_normal[3 * r + k] = static_cast<float>(weights_.bse * ((diff > 0) - (diff < 0)) / used);
        }
      }
      stats.bse = stats.normal;
    } else {
      std::vector<float> observed(bse_rays.size() * K);
      std::vector<BseRay> bse_inputs;
      for (std::size_t j = 0; j < bse_rays.size(); ++j) {
        const int r = bse_rays[j];
        const TrainingView& view = scene_.views[ray_view[r]];
        for (int i = 0; i < K; ++i) observed[j * K + i] = view.segments[i].data()[ray_pixel[r]];
        bse_inputs.push_back({normal[r], &view.camera->R(), observed.data() + j * K});
      }
      BseLossOptions bse_options;
      bse_options.shadow_mask = options_.shadow_mask && step_ >= options_.shadow_mask_start_step;
      bse_options.shadow_alpha = weights_.shadow_alpha;
      bse_options.simplified = options_.gradient_mode == GradientMode::kSimplified;
      std::vector<float> d_bse_normal(3 * bse_rays.size());
      const BseLossResult result = BseLoss(bse_inputs, bse_model_, bse_params, bse_options,
                                           weights_.bse, d_bse_normal, d_bse);
      stats.bse = result.loss;
      stats.bse_kept_fraction = result.total ? static_cast<double>(result.kept) / result.total : 0;
      for (std::size_t j = 0; j < bse_rays.size(); ++j)
        for (int k = 0; k < 3; ++k) d_normal[3 * bse_rays[j] + k] = d_bse_normal[3 * j + k];
      if (weights_.reg > 0) stats.reg = BseRegularizer(bse_params, weights_.reg, d_bse);
    }
  }
  stats.loss = weights_.depth * stats.depth + weights_.eikonal * stats.eikonal +
               weights_.sparse * stats.sparse + weights_.bse * stats.bse + weights_.reg * stats.reg;

  // Backward: renderer per ray, then the field once for all samples.
  std::vector<float> d_sdf(N), d_grad(3 * N);
  double d_s = 0;
#pragma omp parallel for schedule(dynamic, 16) reduction(+ : d_s)
  for (int r = 0; r < R; ++r) {
    const std::int64_t b = batch.ray_begin[r];
    const Eigen::Vector3f dn(d_normal[3 * r], d_normal[3 * r + 1], d_normal[3 * r + 2]);
    double ray_ds = 0;
    CompositeRayBackward<float>(samples_of(r), rays[r].direction.cast<float>(), neus, d_depth[r],
                                dn, 0.0f, d_sdf.data() + b, d_grad.data() + 3 * b, &ray_ds);
    d_s += ray_ds;
  }
  for (std::size_t i = 0; i < N; ++i) d_sdf[i] += d_sdf_direct[i];
  for (std::size_t i = 0; i < 3 * N; ++i) d_grad[i] += d_grad_direct[i];
  field_->Backward(batch.position.data(), N, d_sdf.data(), d_grad.data());
  store_.gradients(variance_group_)[0] += static_cast<float>(d_s * 10.0 * s_value);  // s = e^{10v}
  if (bse_on) PackBseGradient(d_bse, K, store_.gradients(bse_group_));

  store_.set_learning_rate(bse_group_, bse_on ? options_.bse_learning_rate : 0.0);
  stats.lr_factor = options_.schedule.Factor(step_);
  adam_.Step(store_, stats.lr_factor);
  budget_.Update(static_cast<std::int64_t>(N));

  stats.rays = R;
  stats.samples = static_cast<std::int64_t>(N);
  stats.s = s_value;
  stats.occupied_fraction = occupancy_.OccupiedFraction();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ++step_;
  return stats;
}

void Trainer::SaveCheckpoint(const std::filesystem::path& folder) const {
  std::filesystem::create_directories(folder);
  SaveParameters(folder / kParamsFile, store_, &adam_);
  // occupancy.bin: the cells' float values, then their inside marks, one byte each.
  const auto& values = occupancy_.values();
  const auto& inside = occupancy_.inside();
  std::vector<std::byte> occupancy(values.size() * sizeof(float) + inside.size());
  std::memcpy(occupancy.data(), values.data(), values.size() * sizeof(float));
  std::memcpy(occupancy.data() + values.size() * sizeof(float), inside.data(), inside.size());
  WriteFileAtomically(folder / kOccupancyFile, occupancy);
  nlohmann::json state = {{"format", kCheckpointFormat},
                          {"step", step_},
                          {"adam_step", adam_.step_count()},
                          {"ray_budget", budget_.state()},
                          {"occupancy_cells", values.size()},
                          {"steps", options_.steps},
                          {"seed", options_.seed}};
  WriteTextAtomically(folder / kStateFile, state.dump(2) + "\n");
}

void Trainer::LoadCheckpoint(const std::filesystem::path& folder) {
  const auto state_path = folder / kStateFile;
  nlohmann::json state;
  try {
    std::ifstream in(state_path);
    if (!in) ThrowFileError(state_path, "missing (not a checkpoint folder)");
    state = nlohmann::json::parse(in);
    if (state.at("format") != kCheckpointFormat)
      ThrowFileError(state_path, "format is not " + std::string(kCheckpointFormat) +
                                     " (written by another version of semfield)");
    if (state.at("seed").get<std::uint64_t>() != options_.seed)
      ThrowFileError(state_path, "was written with another seed; resume needs the same settings");
  } catch (const nlohmann::json::exception& e) {
    ThrowFileError(state_path, std::string("corrupt: ") + e.what());
  }
  const std::vector<std::byte> occupancy = ReadFileBytes(folder / kOccupancyFile);
  const std::size_t cells = occupancy_.values().size();
  if (occupancy.size() != cells * (sizeof(float) + 1) ||
      state["occupancy_cells"].get<std::size_t>() != cells)
    ThrowFileError(folder / kOccupancyFile, "does not match the occupancy grid's size");
  AdamW adam = adam_;
  LoadParameters(folder / kParamsFile, store_, &adam);
  if (adam.step_count() != state["adam_step"].get<std::int64_t>())
    ThrowFileError(folder / kParamsFile, "belongs to another step than state.json");
  adam_ = std::move(adam);
  std::memcpy(occupancy_.values().data(), occupancy.data(), cells * sizeof(float));
  std::memcpy(occupancy_.inside().data(), occupancy.data() + cells * sizeof(float), cells);
  step_ = state["step"].get<int>();
  if (step_ > 0) occupancy_.RefreshBits();  // at step 0 the grid has not been updated yet
  budget_.set_state(state["ray_budget"].get<double>());
}

}  // namespace semfield
