#pragma once
// The SDF field of SPEC §4: a multi-resolution hash grid (Müller et al. 2022) feeding a
// one-hidden-layer, weight-normalised MLP, with fused first- and second-order derivatives.
//
// Coordinates. Points are in training coordinates (SPEC §3) and are mapped to the unit cube
// by the field's domain box: u = (x − lo) / (hi − lo). The MLP sees concat(2u − 1,
// encoding(u)); f is the MLP output, read as a distance in training units, and ∇ₓf is
// taken with respect to training coordinates (it carries the per-axis 1/extent of the box).
// Points outside the box are clamped to the cube for the encoding only: along a clamped
// axis the encoding is constant, and f keeps varying through the 2u − 1 input, so f stays
// continuous and its gradient there is that of the xyz input alone.
//
// Arrays. points, grad and dL/d(∇ₓf) are n × 3 floats, xyz of one point after another;
// f and dL/df are n floats.
//
// Threads. Each call runs an OpenMP team of FieldOptions::threads. Results do not
// depend on the thread count, bit for bit: per-point outputs are computed by one thread
// each; hash-table gradients are accumulated one level per thread, in point order; MLP
// gradients are summed over fixed blocks of points in block order. The const calls keep no
// state in the field: their buffers are the caller's (FieldScratch, FieldBatch), so threads
// may evaluate one field at once, each with its own. Backward runs one call at a time.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include "semfield/core/enum_names.h"
#include "semfield/core/scene_box.h"
#include "semfield/field/parameter_store.h"

namespace semfield {

enum class Activation { kSoftplus, kRelu };
template <>
struct EnumNames<Activation> {
  static constexpr std::string_view kWhat = "activation";
  static constexpr EnumName<Activation> kNames[] = {{Activation::kSoftplus, "softplus"},
                                                    {Activation::kRelu, "relu"}};
};

struct FieldOptions {
  int levels = 16;                     // hash-grid levels L
  int features = 2;                    // features per level F (1, 2, 4 or 8)
  int log2_table_size = 19;            // T = 2^19 entries per level
  int base_resolution = 32;            // cells per axis of the coarsest level
  double per_level_scale = 1.3195079;  // resolution ratio of consecutive levels
  int hidden = 64;                     // hidden units of the MLP
  Activation activation = Activation::kSoftplus;
  double softplus_beta = 100;   // softplus(z) = log(1 + exp(βz)) / β
  uint64_t seed = 0;            // initialisation (SPEC §4)
  double learning_rate = 0.01;  // of both groups, "hash_grid" and "mlp" (SPEC §7)
  double weight_decay = 0.01;   // of both groups (SPEC §7)
  int threads = 0;              // OpenMP threads per call; 0: OpenMP's default

  void Check(std::string_view prefix = {}) const;  // InputError naming the bad setting
};

namespace field_internal {
struct FieldShape;
template <typename T>
class Workspace;
}  // namespace field_internal

class SdfField;

// The context of a training pass, as tiny-cuda-nn's forward returns one for its backward:
// the encoding of one batch of points (values and Jacobians, about 620 bytes per point with
// the SPEC grid), filled by SdfField::ForwardForTraining and consumed by the Backward that
// takes it, which then reads no table entry again. Its buffers are kept for the next batch.
class FieldBatch {
 public:
  FieldBatch();
  ~FieldBatch();
  FieldBatch(FieldBatch&&) noexcept;
  FieldBatch& operator=(FieldBatch&&) noexcept;

  std::size_t size() const { return count_; }  // points of the pending pass

 private:
  friend class SdfField;
  std::unique_ptr<field_internal::Workspace<float>> workspace_;
  const SdfField* field_ = nullptr;
  const float* points_ = nullptr;
  std::size_t count_ = 0;
};

// The buffers of the field's inference calls (Forward, ForwardWithGradient), owned by the
// caller. Keep one across calls: its buffers grow to the largest batch and serve every call.
class FieldScratch {
 public:
  FieldScratch();
  ~FieldScratch();
  FieldScratch(FieldScratch&&) noexcept;
  FieldScratch& operator=(FieldScratch&&) noexcept;

 private:
  friend class SdfField;
  std::unique_ptr<field_internal::Workspace<float>> workspace_;
};

class SdfField {
 public:
  // Adds the groups "hash_grid" (lazy, rows of `features` floats, level after level) and
  // "mlp" to the store and initialises them as SPEC §4 says. domain: the box mapped to the
  // unit cube, in training coordinates.
  SdfField(const FieldOptions& options, const SceneBox& domain, ParameterStore& store);
  ~SdfField();
  SdfField(const SdfField&) = delete;
  SdfField& operator=(const SdfField&) = delete;

  // f(x). f: n floats.
  void Forward(const float* points, size_t n, float* f, FieldScratch& scratch) const;
  // f(x) and ∇ₓf(x); either output may be null (grad null: the cost of Forward).
  void ForwardWithGradient(const float* points, size_t n, float* f, float* grad,
                           FieldScratch& scratch) const;
  // ForwardWithGradient (grad not null) for a training pass: the batch's encoding goes into
  // `batch` for Backward(batch, ...), so that each point's corners are fetched once per pass.
  // The points array must stay alive and unchanged until then, and so must the parameters.
  void ForwardForTraining(const float* points, size_t n, float* f, float* grad,
                          FieldBatch& batch) const;
  // Adds dL/dΘ to the store's gradients of "hash_grid" and "mlp" (and sets the touched flag
  // of every hash row the points reach), for a loss whose derivatives per point are
  // dl_df (n floats) and dl_dgrad (n × 3 floats). Either may be null, meaning zero.
  void Backward(const float* points, size_t n, const float* dl_df, const float* dl_dgrad);
  // The same for the points of a ForwardForTraining of this field, from its batch, which it
  // consumes (std::logic_error for a batch that is not a pending pass of this field).
  void Backward(FieldBatch& batch, const float* dl_df, const float* dl_dgrad);

  // The sizes of a field with these options, known before one is made (memory estimates).
  struct Size {
    std::size_t table_rows = 0;                // hash-grid rows, all levels
    std::size_t parameters = 0;                // floats of "hash_grid" and "mlp"
    std::size_t training_bytes_per_point = 0;  // a FieldBatch's encoding of one point
  };
  static Size SizeOf(const FieldOptions& options);

  const FieldOptions& options() const { return options_; }
  const SceneBox& domain() const { return domain_; }
  ParameterGroupId hash_grid_group() const { return hash_grid_; }
  ParameterGroupId mlp_group() const { return mlp_; }

 private:
  FieldOptions options_;
  SceneBox domain_;
  ParameterStore& store_;
  ParameterGroupId hash_grid_;
  ParameterGroupId mlp_;
  std::unique_ptr<field_internal::FieldShape> shape_;
  std::unique_ptr<field_internal::Workspace<float>> backward_workspace_;  // Backward(points, …)'s
};

}  // namespace semfield
