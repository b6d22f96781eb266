#include "semfield/field/sdf_field.h"

#include <cmath>
#include <numbers>
#include <random>

#include "semfield/core/error.h"
#include "semfield/field/field_kernel.h"

namespace semfield {

void FieldOptions::Check(std::string_view prefix) const {
  if (levels < 1 || levels > 32) ThrowSettingError(prefix, "levels", "must lie in [1, 32]");
  if (features != 1 && features != 2 && features != 4 && features != 8)
    ThrowSettingError(prefix, "features", "must be 1, 2, 4 or 8");
  if (log2_table_size < 4 || log2_table_size > 24)
    ThrowSettingError(prefix, "log2_table_size", "must lie in [4, 24]");
  if (base_resolution < 1 || base_resolution > 1 << 20)
    ThrowSettingError(prefix, "base_resolution", "must lie in [1, 2^20]");
  if (!(per_level_scale >= 1 && per_level_scale <= 4))
    ThrowSettingError(prefix, "per_level_scale", "must lie in [1, 4]");
  // The hashed coordinates are 32-bit vertex indices.
  if (base_resolution * std::pow(per_level_scale, levels - 1) > 1 << 20)
    ThrowSettingError(prefix, "per_level_scale", "the finest level exceeds 2^20 cells per axis");
  if (hidden < 1 || hidden > 1024) ThrowSettingError(prefix, "hidden", "must lie in [1, 1024]");
  if (!(softplus_beta >= 1e-6 && softplus_beta <= 1e6))
    ThrowSettingError(prefix, "softplus_beta", "must lie in [1e-6, 1e6]");
  if (threads < 0 || threads > 1024)
    ThrowSettingError(prefix, "threads", "must lie in [0, 1024] (0: OpenMP's default)");
  ParameterGroupOptions{learning_rate, weight_decay, 0}.Check(prefix);
}

namespace field_internal {

FieldShape MakeShape(const FieldOptions& options) {
  options.Check();
  FieldShape shape;
  shape.levels = options.levels;
  shape.features = options.features;
  shape.hidden = options.hidden;
  shape.inputs = 3 + options.levels * options.features;
  shape.table_size = 1u << options.log2_table_size;
  shape.activation = options.activation;
  shape.softplus_beta = options.softplus_beta;
  size_t first_row = 0;
  for (int l = 0; l < options.levels; ++l) {
    GridLevel level;
    // SPEC's scale 1.3195079 is 2^0.4 rounded down, so 32·1.3195079^15 = 2047.9998: the
    // tolerance makes the finest level the intended 2048.
    level.resolution = static_cast<int>(
        std::floor(options.base_resolution * std::pow(options.per_level_scale, l) + 1e-3));
    const double vertices = std::pow(level.resolution + 1.0, 3);
    level.dense = vertices <= shape.table_size;
    level.rows = level.dense ? static_cast<size_t>(vertices) : shape.table_size;
    level.first_row = first_row;
    first_row += level.rows;
    shape.grid.push_back(level);
  }
  shape.table_rows = first_row;
  const size_t hd = options.hidden;
  shape.v1 = 0;
  shape.g1 = hd * shape.inputs;
  shape.b1 = shape.g1 + hd;
  shape.v2 = shape.b1 + hd;
  shape.g2 = shape.v2 + hd;
  shape.b2 = shape.g2 + 1;
  shape.mlp_size = shape.b2 + 1;
  return shape;
}

}  // namespace field_internal

namespace {

// SPEC §4: table entries U(−1e−4, 1e−4); geometric initialisation of the MLP, with the
// weight-norm gains set to the initial row norms so that W starts equal to v.
void Initialise(const field_internal::FieldShape& shape, uint64_t seed, std::span<float> table,
                std::span<float> mlp) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> entry(-1e-4f, 1e-4f);
  for (float& e : table) e = entry(rng);
  const int hd = shape.hidden, in = shape.inputs;
  std::normal_distribution<double> xyz(0.0, std::sqrt(2.0) / std::sqrt(hd));
  for (int j = 0; j < hd; ++j) {
    float* v = mlp.data() + shape.v1 + static_cast<size_t>(j) * in;
    double norm2 = 0;
    for (int k = 0; k < in; ++k) {
      v[k] = k < 3 ? static_cast<float>(xyz(rng)) : 0.0f;
      norm2 += double(v[k]) * v[k];
    }
    mlp[shape.g1 + j] = static_cast<float>(std::sqrt(norm2));
    mlp[shape.b1 + j] = 0.0f;
  }
  std::normal_distribution<double> out(std::sqrt(std::numbers::pi) / std::sqrt(hd), 1e-4);
  double norm2 = 0;
  for (int j = 0; j < hd; ++j) {
    mlp[shape.v2 + j] = static_cast<float>(out(rng));
    norm2 += double(mlp[shape.v2 + j]) * mlp[shape.v2 + j];
  }
  mlp[shape.g2] = static_cast<float>(std::sqrt(norm2));
  mlp[shape.b2] = -0.5f;
}

}  // namespace

SdfField::Size SdfField::SizeOf(const FieldOptions& options) {
  const field_internal::FieldShape shape = field_internal::MakeShape(options);
  const std::size_t encoded = static_cast<std::size_t>(shape.levels) * shape.features;
  // The batch's unit, centred and slope (3 each), encoding (E) and Jacobian (3E) per point.
  return {shape.table_rows, shape.table_rows * shape.features + shape.mlp_size,
          (9 + 4 * encoded) * sizeof(float)};
}

SdfField::SdfField(const FieldOptions& options, const SceneBox& domain, ParameterStore& store)
    : options_(options),
      domain_(domain),
      store_(store),
      shape_(std::make_unique<field_internal::FieldShape>(field_internal::MakeShape(options))),
      backward_workspace_(std::make_unique<field_internal::Workspace<float>>()) {
  domain_.Check();
  hash_grid_ = store_.AddGroup(
      "hash_grid", shape_->table_rows * options.features,
      {options.learning_rate, options.weight_decay, static_cast<size_t>(options.features)});
  mlp_ = store_.AddGroup("mlp", shape_->mlp_size, {options.learning_rate, options.weight_decay, 0});
  Initialise(*shape_, options.seed, store_.values(hash_grid_), store_.values(mlp_));
}

SdfField::~SdfField() = default;

FieldScratch::FieldScratch() : workspace_(std::make_unique<field_internal::Workspace<float>>()) {}
FieldScratch::~FieldScratch() = default;
FieldScratch::FieldScratch(FieldScratch&&) noexcept = default;
FieldScratch& FieldScratch::operator=(FieldScratch&&) noexcept = default;

void SdfField::Forward(const float* points, size_t n, float* f, FieldScratch& scratch) const {
  ForwardWithGradient(points, n, f, nullptr, scratch);
}

void SdfField::ForwardWithGradient(const float* points, size_t n, float* f, float* grad,
                                   FieldScratch& scratch) const {
  const field_internal::FieldParams<float> params{store_.values(hash_grid_).data(),
                                                  store_.values(mlp_).data()};
  field_internal::Evaluate(*shape_, domain_, params, points, n, f, grad, options_.threads,
                           *scratch.workspace_);
}

FieldBatch::FieldBatch() : workspace_(std::make_unique<field_internal::Workspace<float>>()) {}
FieldBatch::~FieldBatch() = default;
FieldBatch::FieldBatch(FieldBatch&&) noexcept = default;
FieldBatch& FieldBatch::operator=(FieldBatch&&) noexcept = default;

void SdfField::ForwardForTraining(const float* points, size_t n, float* f, float* grad,
                                  FieldBatch& batch) const {
  if (!grad && n > 0)
    throw std::logic_error("SdfField::ForwardForTraining needs the gradient output");
  const field_internal::FieldParams<float> params{store_.values(hash_grid_).data(),
                                                  store_.values(mlp_).data()};
  batch.field_ = nullptr;
  batch.count_ = 0;
  field_internal::Evaluate(*shape_, domain_, params, points, n, f, grad, options_.threads,
                           *batch.workspace_, /*keep_batch=*/true);
  batch.field_ = this;
  batch.points_ = points;
  batch.count_ = n;
}

void SdfField::Backward(const float* points, size_t n, const float* dl_df, const float* dl_dgrad) {
  const field_internal::FieldParams<float> params{store_.values(hash_grid_).data(),
                                                  store_.values(mlp_).data()};
  const field_internal::FieldGradients<float> grads{store_.gradients(hash_grid_).data(),
                                                    store_.touched_rows(hash_grid_).data(),
                                                    store_.gradients(mlp_).data()};
  field_internal::Backward(*shape_, domain_, params, points, n, dl_df, dl_dgrad, grads,
                           options_.threads, *backward_workspace_);
}

void SdfField::Backward(FieldBatch& batch, const float* dl_df, const float* dl_dgrad) {
  if (batch.field_ != this)
    throw std::logic_error("SdfField::Backward: the batch is not a pending pass of this field");
  const field_internal::FieldParams<float> params{store_.values(hash_grid_).data(),
                                                  store_.values(mlp_).data()};
  const field_internal::FieldGradients<float> grads{store_.gradients(hash_grid_).data(),
                                                    store_.touched_rows(hash_grid_).data(),
                                                    store_.gradients(mlp_).data()};
  field_internal::Backward(*shape_, domain_, params, batch.points_, batch.count_, dl_df, dl_dgrad,
                           grads, options_.threads, *batch.workspace_);
  batch.field_ = nullptr;
  batch.count_ = 0;
}

}  // namespace semfield
