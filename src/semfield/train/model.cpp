#include "semfield/train/model.h"

#include <cmath>

#include "semfield/core/error.h"
#include "semfield/field/parameter_file.h"
#include "semfield/io/atomic_file.h"

namespace semfield {
namespace {

constexpr char kParamsFile[] = "params.bin";
constexpr char kOccupancyFile[] = "occupancy.bin";

}  // namespace

Model::Model(const Dataset& dataset, const TrainingOptions& options)
    : dataset_(dataset),
      scene_(PrepareTrainingScene(dataset, DatasetSceneBox(dataset, options.scene_box),
                                  options.training_half_extent,
                                  options.gradient_mode == GradientMode::kSingleView)),
      march_(options.march),
      anneal_(options.anneal),
      occupancy_(scene_.training_box, options.occupancy),
      bse_model_(dataset.manifest.segment_azimuths_deg) {
  march_.step = MarchStep(options, dataset, scene_.scene_box);
  march_.stratified = false;
  // The single-view ablation uses no forward model, hence no (pixel, segment) pairs to mask.
  if (options.predicted_shadows.enabled && options.gradient_mode != GradientMode::kSingleView)
    PredictShadows(scene_, dataset.manifest.segment_azimuths_deg, options.predicted_shadows);
  field_ = std::make_unique<SdfField>(options.field, scene_.training_box, store_);
  const double physical_decay = options.decay_all_groups ? options.field.weight_decay : 0.0;
  variance_group_ = store_.AddGroup("variance", 1, {options.s_learning_rate, physical_decay, 0});
  store_.values(variance_group_)[0] = static_cast<float>(options.initial_variance);
  const int K = dataset.SegmentCount();
  // Physical parameters get no weight decay (unless decay_all_groups): shrinking a detector
  // gain towards 0 has no meaning. The learning rate stays 0 until the trainer's BSE warm-up
  // ends.
  bse_group_ = store_.AddGroup("bse", 3 * K + 4, {0.0, physical_decay, 0});
  BseParameters start = BseParameters::Initial(K);
  // The guess is the full model's Φ; the ablations start from SPEC's, as their model forms differ.
  const auto& guess = dataset.manifest.detector_guess;
  if (guess && options.detector_guess && options.gradient_mode == GradientMode::kFull) {
    start.c = guess->c;
    start.d = guess->d;
    start.e = guess->e;
  }
  auto flat = store_.values(bse_group_);
  for (int i = 0; i < K; ++i) {
    flat[i] = static_cast<float>(start.c[i]);
    flat[K + i] = static_cast<float>(start.d[i]);
    flat[2 * K + i] = static_cast<float>(start.e[i]);
  }
}

Model::~Model() = default;

SdfFunction Model::Sdf() const {
  auto scratch = std::make_shared<FieldScratch>();
  return [this, scratch](const float* p, std::size_t n, float* f) {
    field_->Forward(p, n, f, *scratch);
  };
}

SdfFunction Model::Sdf(FieldScratch& scratch) const {
  return [this, &scratch](const float* p, std::size_t n, float* f) {
    field_->Forward(p, n, f, scratch);
  };
}

double Model::s() const { return std::exp(10.0 * store_.values(variance_group_)[0]); }

NeusSettings Model::neus() const { return {s(), anneal_.Ratio(step_)}; }

BseParameters Model::bse_parameters() const {
  const int K = bse_model_.SegmentCount();
  const auto flat = store_.values(bse_group_);
  BseParameters p = BseParameters::Initial(K);
  p.c.assign(flat.begin(), flat.begin() + K);
  p.d.assign(flat.begin() + K, flat.begin() + 2 * K);
  p.e.assign(flat.begin() + 2 * K, flat.begin() + 3 * K);
  for (int k = 0; k < 4; ++k) p.p[k] = flat[3 * K + k];
  return p;
}

void Model::AddBseGradient(const BseParameters& g) {
  const int K = bse_model_.SegmentCount();
  auto flat = store_.gradients(bse_group_);
  for (int i = 0; i < K; ++i) {
    flat[i] += static_cast<float>(g.c[i]);
    flat[K + i] += static_cast<float>(g.d[i]);
    flat[2 * K + i] += static_cast<float>(g.e[i]);
  }
  for (int k = 0; k < 4; ++k) flat[3 * K + k] += static_cast<float>(g.p[k]);
}

void Model::Save(const std::filesystem::path& folder, const AdamW* optimiser) const {
  std::filesystem::create_directories(folder);
  SaveParameters(folder / kParamsFile, store_, optimiser);
  WriteFileAtomically(folder / kOccupancyFile, occupancy_.State());
}

void Model::Load(const std::filesystem::path& folder, AdamW* optimiser) {
  const std::filesystem::path occupancy_path = folder / kOccupancyFile;
  const std::vector<std::byte> occupancy = ReadFileBytes(occupancy_path);
  if (occupancy.size() != occupancy_.StateSize())
    ThrowFileError(occupancy_path, "does not match the occupancy grid's size");
  LoadParameters(folder / kParamsFile, store_, optimiser);  // all or nothing
  occupancy_.SetState(occupancy);
}

}  // namespace semfield
