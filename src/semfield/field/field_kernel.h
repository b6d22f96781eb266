#pragma once
// Internal to the field module and its tests: the fused hash-grid + MLP kernels of SPEC §4,
// templated on the scalar type, so that the float32 production path and the float64 path
// of the finite-difference checks are one code.
//
// A batch is processed in chunks of kChunkPoints points, each in three phases:
//   A. encoding, one level at a time for the whole chunk (the level's table, 4 MB, stays in
//      cache while every point of the chunk reads its 8 corners), threads splitting points;
//   B. the MLP, forward and backward, on blocks of kBlockPoints points as small matrix
//      products (Eigen), threads splitting blocks;
//   C. (backward only) the scatter of dL/d(encoding) into the table's gradient, threads
//      splitting levels, so that no two threads add into the same row and every row's sum
//      runs in point order.
//
// Derivatives, per point, with in = concat(2u − 1, enc) (35 values), z = W₁·in + b₁,
// h = σ(z) (softplus or ReLU), f = w₂·h + b₂ and J = ∂in/∂x (35 × 3):
//   ∇ₓf = Jᵀ μ with μ = W₁ᵀ ρ, ρ = w₂ ⊙ σ'(z).
// For L = a·f + b·∇ₓf, with ζ = W₁·(J b) and δ = w₂ ⊙ (a σ'(z) + σ''(z) ζ):
//   dL/dw₂ = a h + σ'(z) ⊙ ζ,  dL/db₂ = a,  dL/db₁ = δ,
//   dL/dW₁ = δ inᵀ + ρ (J b)ᵀ,
//   dL/d(corner c, feature k) = (W₁ᵀ δ)_k w_c + μ_k (b · ∂w_c/∂x),
// where w_c is the corner's trilinear weight and ∂w_c/∂x its closed-form spatial
// derivative. Weight normalisation W = g v/‖v‖ is applied once per call to get W₁, w₂, and
// its backward runs once per call on the accumulated dL/dW.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include <omp.h>
#include <Eigen/Core>

#include "semfield/core/scene_box.h"
#include "semfield/field/sdf_field.h"

namespace semfield::field_internal {

struct GridLevel {
  int resolution = 0;    // cells per axis; the level has resolution + 1 vertices per axis
  bool dense = false;    // (resolution + 1)³ ≤ T: indexed densely, else by the spatial hash
  size_t rows = 0;       // table rows of the level, min(T, (resolution + 1)³)
  size_t first_row = 0;  // of the level in the "hash_grid" group
};

// Sizes and offsets that follow from FieldOptions.
struct FieldShape {
  int levels = 0;
  int features = 0;
  int hidden = 0;
  int inputs = 0;  // 3 + levels·features
  uint32_t table_size = 0;
  std::vector<GridLevel> grid;
  size_t table_rows = 0;
  Activation activation = Activation::kSoftplus;
  double softplus_beta = 100;
  // Layout of the "mlp" group: V₁ (hidden × inputs, row by row), g₁, b₁ (hidden each),
  // v₂ (hidden), g₂, b₂. The weights are W₁ = diag(g₁/‖V₁ row‖)·V₁ and w₂ = g₂ v₂/‖v₂‖.
  size_t v1 = 0, g1 = 0, b1 = 0, v2 = 0, g2 = 0, b2 = 0, mlp_size = 0;
};

FieldShape MakeShape(const FieldOptions& options);

// Points per chunk: large enough that one level sweep reads most of a level's rows several
// times, so the level stays cached across the sweep (larger chunks gain little more:
// bench/README.md "Field"), small enough that the chunk's buffers stay modest (65536 points:
// 10 MB for f, 36 MB with ∇ₓf).
inline constexpr size_t kChunkPoints = 65536;
inline constexpr int kBlockPoints = 128;

// SPEC §4: (x·1 ⊕ y·2654435761 ⊕ z·805459861) mod T, T a power of two.
inline uint32_t SpatialHash(uint32_t x, uint32_t y, uint32_t z, uint32_t table_mask) {
  return (x ^ (y * 2654435761u) ^ (z * 805459861u)) & table_mask;
}

// Points whose corners are located, and their rows prefetched, before any is read: the
// reads of a group are then in flight together instead of one point's at a time (the
// encoding is bound by the latency of these scattered reads, not by arithmetic).
inline constexpr int kGroupPoints = 32;

// The cells holding a group of unit-cube points at one level.
template <typename T>
struct CellGroup {
  uint32_t row[kGroupPoints][8];  // table rows of the 8 corners (with the level's first_row)
  T t[kGroupPoints][3];           // position in the cell, [0, 1] per axis
};

// Cells of points [p0, p0 + count) of the chunk; prefetches the rows of `rows_to_prefetch`
// (the table, or its gradient, `features` floats per row) for reading or writing.
template <typename T, bool kForWrite>
inline void LocateGroup(const GridLevel& level, uint32_t table_mask, const T* unit, size_t stride,
                        size_t p0, int count, const T* rows_to_prefetch, int features,
                        CellGroup<T>& cells) {
  const int n = level.resolution;
  const T res = static_cast<T>(n);
  const uint32_t side = static_cast<uint32_t>(n) + 1;
  for (int g = 0; g < count; ++g) {
    uint32_t i[3];
    for (int a = 0; a < 3; ++a) {
      const T p = unit[a * stride + p0 + g] * res;
      // u ∈ [0, 1], so the cast floors; u = 1 falls in the last cell with t = 1.
      const int c = std::min(static_cast<int>(p), n - 1);
      i[a] = static_cast<uint32_t>(c);
      cells.t[g][a] = p - static_cast<T>(c);
    }
    for (int c = 0; c < 8; ++c) {
      const uint32_t x = i[0] + (c & 1), y = i[1] + ((c >> 1) & 1), z = i[2] + ((c >> 2) & 1);
      const uint32_t index =
          level.dense ? x + side * (y + side * z) : SpatialHash(x, y, z, table_mask);
      const uint32_t row = static_cast<uint32_t>(level.first_row) + index;
      cells.row[g][c] = row;
      __builtin_prefetch(rows_to_prefetch + static_cast<size_t>(row) * features, kForWrite);
    }
  }
}

// Trilinear weights of the 8 corners and their derivatives ∂w/∂t per axis.
template <typename T, bool kWithDerivatives>
inline void CornerWeights(const T t[3], T w[8], T dw[3][8]) {
  const T lx[2] = {1 - t[0], t[0]}, ly[2] = {1 - t[1], t[1]}, lz[2] = {1 - t[2], t[2]};
  for (int c = 0; c < 8; ++c) {
    const int bx = c & 1, by = (c >> 1) & 1, bz = (c >> 2) & 1;
    w[c] = lx[bx] * ly[by] * lz[bz];
    if (!kWithDerivatives) continue;
    dw[0][c] = (bx ? 1 : -1) * ly[by] * lz[bz];
    dw[1][c] = (by ? 1 : -1) * lx[bx] * lz[bz];
    dw[2][c] = (bz ? 1 : -1) * lx[bx] * ly[by];
  }
}

// x ≥ +0 ? if_non_negative : if_negative, by the sign bit. GCC treats a floating-point
// comparison as an operation that may trap (IEEE traps are on: no -ffast-math) and will not
// vectorise a loop that selects on one; integer operations on the bits it vectorises.
inline float SelectBySign(float x, float if_non_negative, float if_negative) {
  const int32_t negative = std::bit_cast<int32_t>(x) >> 31;  // all ones if the sign is set
  return std::bit_cast<float>((std::bit_cast<int32_t>(if_non_negative) & ~negative) |
                              (std::bit_cast<int32_t>(if_negative) & negative));
}

// exp(y) for y ≤ 0 without a libm call, so that loops over the hidden units vectorise
// (libm's expf and log1pf, a call per hidden unit, took a large share of the forward pass:
// bench/README.md "Field"). Cody–Waite reduction and Cephes' degree-6 polynomial: relative
// error below 2e−7; y < −87 is taken as −87 (exp ≈ 1.6e−38, zero for every sum it enters).
inline float ExpNonPositive(float y) {
  y = SelectBySign(y + 87.0f, y, -87.0f);
  const float n = (y * 1.44269504f + 12582912.0f) - 12582912.0f;  // round to nearest
  float r = y - n * 0.693359375f;
  r = r - n * -2.12194440e-4f;
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const float e = p * r * r + r + 1.0f;
  return e * std::bit_cast<float>((static_cast<int32_t>(n) + 127) << 23);
}

// log(1 + e) for e ∈ [0, 1], as 2·atanh(s) with s = e/(2 + e) ≤ 1/3: the series to s¹⁵
// leaves a relative error below 3e−9.
inline float Log1pUnit(float e) {
  const float s = e / (2.0f + e);
  const float s2 = s * s;
  float p = 1.0f / 15;
  p = p * s2 + 1.0f / 13;
  p = p * s2 + 1.0f / 11;
  p = p * s2 + 1.0f / 9;
  p = p * s2 + 1.0f / 7;
  p = p * s2 + 1.0f / 5;
  p = p * s2 + 1.0f / 3;
  p = p * s2 + 1.0f;
  return 2.0f * s * p;
}

// Hidden activation over a block (hidden × points, column by column): h = σ(z + b₁) and,
// per flag, σ' and σ''. Softplus is evaluated without overflow:
// log(1 + e^{βz})/β = max(z, 0) + log1p(e^{−β|z|})/β, and logistic(βz) = 1/(1 + e) or
// e/(1 + e) with e = e^{−β|z|}. float uses the branch-free exp and log1p above, double (the
// gradient checks) libm's. The flags are template arguments so that the loop vectorises.
template <typename T, bool kH, bool kD1, bool kD2>
void ActivateImpl(Activation kind, T beta, int hidden, int points, const T* z, const T* bias, T* h,
                  T* d1, T* d2) {
  for (int p = 0; p < points; ++p) {
    const size_t o = static_cast<size_t>(p) * hidden;
    if (kind == Activation::kRelu) {
      for (int j = 0; j < hidden; ++j) {
        const T v = z[o + j] + bias[j];
        if (kH) h[o + j] = v > 0 ? v : T(0);
        if (kD1) d1[o + j] = v > 0 ? T(1) : T(0);
        if (kD2) d2[o + j] = 0;
      }
      continue;
    }
    for (int j = 0; j < hidden; ++j) {
      const T v = z[o + j] + bias[j];
      const T x = -beta * std::abs(v);
      if constexpr (std::is_same_v<T, float>) {
        const float e = ExpNonPositive(x);
        const float r = 1 / (1 + e);
        if (kH) h[o + j] = SelectBySign(v, v, 0.0f) + Log1pUnit(e) / beta;
        if (kD1) d1[o + j] = SelectBySign(v, r, e * r);  // logistic(βz)
        if (kD2) d2[o + j] = beta * e * r * r;           // β·logistic·(1 − logistic)
      } else {
        const double e = std::exp(x);
        const double r = 1 / (1 + e);
        if (kH) h[o + j] = std::max(v, 0.0) + std::log1p(e) / beta;
        if (kD1) d1[o + j] = v >= 0 ? r : e * r;
        if (kD2) d2[o + j] = beta * e * r * r;
      }
    }
  }
}

template <typename T>
using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
template <typename T>
using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
// Features × points views of the chunk's structure-of-arrays buffers.
template <typename T>
using RowsMap = Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>, 0,
                           Eigen::OuterStride<>>;
template <typename T>
using ConstRowsMap =
    Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>, 0,
               Eigen::OuterStride<>>;

// Parameters as the kernels read them.
template <typename T>
struct FieldParams {
  const T* table;  // table_rows × features
  const T* mlp;    // mlp_size, FieldShape's layout
};

// Where Backward accumulates.
template <typename T>
struct FieldGradients {
  T* table;          // table_rows × features
  uint8_t* touched;  // table_rows flags
  T* mlp;            // mlp_size
};

// Scratch buffers of a call; kept between calls so that a batch does not page-fault fresh
// memory.
template <typename T>
class Workspace {
 public:
  std::vector<T> unit;      // 3 × chunk: u clamped to [0, 1]
  std::vector<T> centred;   // 3 × chunk: 2u − 1 (not clamped)
  std::vector<T> slope;     // 3 × chunk: ∂u/∂x per axis (0 where clamped), times b if backward
  std::vector<T> enc;       // E × chunk, E = levels·features; backward: then W₁ᵀδ
  std::vector<T> jac;       // 3 × E × chunk (forward with gradient) or E × chunk (J b; then μ)
  std::vector<T> partials;  // per block of a chunk: dL/d(W₁, b₁, w₂, b₂)
  std::vector<T> dweights;  // dL/d(W₁, b₁, w₂, b₂) of the call
  // Set by an Evaluate that kept its whole batch (one chunk): the points it encoded, for
  // the Backward of the same batch; cleared by that Backward.
  const T* saved_points = nullptr;
  size_t saved_count = 0;
};

// Effective (weight-normalised) MLP weights and the box mapping of one call.
template <typename T>
struct Network {
  Matrix<T> w1;  // hidden × inputs
  Vector<T> b1;
  Vector<T> w2;
  T b2;
  T lo[3];
  T inv_extent[3];

  Network(const FieldShape& shape, const SceneBox& box, const T* mlp) {
    const int hd = shape.hidden, in = shape.inputs;
    w1.resize(hd, in);
    b1.resize(hd);
    w2.resize(hd);
    for (int j = 0; j < hd; ++j) {
      const T* v = mlp + shape.v1 + static_cast<size_t>(j) * in;
      T norm2 = 0;
      for (int k = 0; k < in; ++k) norm2 += v[k] * v[k];
      const T s = mlp[shape.g1 + j] / std::sqrt(norm2);
      for (int k = 0; k < in; ++k) w1(j, k) = s * v[k];
      b1[j] = mlp[shape.b1 + j];
    }
    T norm2 = 0;
    for (int j = 0; j < hd; ++j) norm2 += mlp[shape.v2 + j] * mlp[shape.v2 + j];
    const T s = mlp[shape.g2] / std::sqrt(norm2);
    for (int j = 0; j < hd; ++j) w2[j] = s * mlp[shape.v2 + j];
    b2 = mlp[shape.b2];
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<T>(box.lo[a]);
      inv_extent[a] = static_cast<T>(1.0 / (box.hi[a] - box.lo[a]));
    }
  }
};

inline int ResolveThreads(int requested) {
  return requested > 0 ? requested : omp_get_max_threads();
}

// Eigen parallelises a product itself when it runs in a team of one thread (an inactive
// region), which changes its blocking and hence its rounding: with one thread the results
// would differ from those with two. Called inside our parallel region, this sets only the
// calling thread's nested team size, for the rest of the region.
inline void SerialEigen() { omp_set_num_threads(1); }

// Per point of the chunk: u, 2u − 1 and ∂u/∂x (scaled by dL/d∇ₓf when given).
template <typename T>
void PrepareChunk(const Network<T>& net, const T* points, const T* dl_dgrad, size_t count,
                  size_t stride, Workspace<T>& ws) {
#pragma omp for schedule(static)
  for (size_t p = 0; p < count; ++p) {
    for (int a = 0; a < 3; ++a) {
      const T u = (points[3 * p + a] - net.lo[a]) * net.inv_extent[a];
      const bool inside = u >= 0 && u <= 1;
      ws.unit[a * stride + p] = std::clamp(u, T(0), T(1));
      ws.centred[a * stride + p] = 2 * u - 1;
      T slope = inside ? net.inv_extent[a] : T(0);
      if (dl_dgrad) slope *= dl_dgrad[3 * p + a];
      ws.slope[a * stride + p] = slope;
    }
  }
}

enum class EncodingMode { kValue, kJacobian, kJacobianTimesB };

// Phase A for one level: enc and, per mode, ∂enc/∂x (3 per feature) or (∂enc/∂x)·b, with
// the number of features known at compile time so that the sums stay in registers.
template <typename T, int NF, EncodingMode kMode>
void EncodeLevelImpl(const FieldShape& shape, int l, const T* table, size_t count, size_t stride,
                     Workspace<T>& ws) {
  constexpr bool kWithDw = kMode != EncodingMode::kValue;
  const GridLevel& level = shape.grid[l];
  const size_t e_total = static_cast<size_t>(shape.levels) * NF;
  const uint32_t mask = shape.table_size - 1;
  const T res = static_cast<T>(level.resolution);
  const int64_t groups = static_cast<int64_t>((count + kGroupPoints - 1) / kGroupPoints);
#pragma omp for schedule(static) nowait
  for (int64_t group = 0; group < groups; ++group) {
    const size_t p0 = static_cast<size_t>(group) * kGroupPoints;
    const int members = static_cast<int>(std::min<size_t>(kGroupPoints, count - p0));
    CellGroup<T> cells;
    LocateGroup<T, false>(level, mask, ws.unit.data(), stride, p0, members, table, NF, cells);
    for (int g = 0; g < members; ++g) {
      const size_t p = p0 + g;
      T w[8], dw[3][8];
      CornerWeights<T, kWithDw>(cells.t[g], w, dw);
      T value[NF] = {};
      T d[3][NF] = {};
      for (int c = 0; c < 8; ++c) {
        const T* e = table + static_cast<size_t>(cells.row[g][c]) * NF;
        for (int f = 0; f < NF; ++f) {
          value[f] += w[c] * e[f];
          if (!kWithDw) continue;
          for (int a = 0; a < 3; ++a) d[a][f] += dw[a][c] * e[f];
        }
      }
      for (int f = 0; f < NF; ++f) {
        const size_t k = static_cast<size_t>(l) * NF + f;
        ws.enc[k * stride + p] = value[f];
        if (kMode == EncodingMode::kJacobian) {
          for (int a = 0; a < 3; ++a)
            ws.jac[(a * e_total + k) * stride + p] = d[a][f] * res * ws.slope[a * stride + p];
        } else if (kMode == EncodingMode::kJacobianTimesB) {
          T jb = 0;
          for (int a = 0; a < 3; ++a) jb += d[a][f] * ws.slope[a * stride + p];
          ws.jac[k * stride + p] = jb * res;
        }
      }
    }
  }
}

template <typename T, int NF>
void EncodeLevelWithMode(const FieldShape& shape, int l, const T* table, EncodingMode mode,
                         size_t count, size_t stride, Workspace<T>& ws) {
  switch (mode) {
    case EncodingMode::kValue:
      return EncodeLevelImpl<T, NF, EncodingMode::kValue>(shape, l, table, count, stride, ws);
    case EncodingMode::kJacobian:
      return EncodeLevelImpl<T, NF, EncodingMode::kJacobian>(shape, l, table, count, stride, ws);
    case EncodingMode::kJacobianTimesB:
      return EncodeLevelImpl<T, NF, EncodingMode::kJacobianTimesB>(shape, l, table, count, stride,
                                                                   ws);
  }
}

template <typename T>
void EncodeLevel(const FieldShape& shape, int l, const T* table, EncodingMode mode, size_t count,
                 size_t stride, Workspace<T>& ws) {
  switch (shape.features) {
    case 1:
      return EncodeLevelWithMode<T, 1>(shape, l, table, mode, count, stride, ws);
    case 2:
      return EncodeLevelWithMode<T, 2>(shape, l, table, mode, count, stride, ws);
    case 4:
      return EncodeLevelWithMode<T, 4>(shape, l, table, mode, count, stride, ws);
    default:
      return EncodeLevelWithMode<T, 8>(shape, l, table, mode, count, stride, ws);
  }
}

// Thread-local matrices of phase B, hidden × block or inputs × block.
template <typename T>
struct BlockScratch {
  Matrix<T> z, h, d1, d2, rho, zeta, delta;
  // Row-major where rows are copied from (or computed along) the chunk's per-feature rows.
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> inputs, jb, b_rows, mu_rows,
      grad_rows;
};

template <typename T>
void FillInputs(const FieldShape& shape, const Workspace<T>& ws, size_t p0, int nb, size_t stride,
                Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& inputs) {
  const int e_total = shape.levels * shape.features;
  inputs.resize(shape.inputs, nb);
  inputs.topRows(3) = ConstRowsMap<T>(ws.centred.data() + p0, 3, nb, Eigen::OuterStride<>(stride));
  inputs.bottomRows(e_total) =
      ConstRowsMap<T>(ws.enc.data() + p0, e_total, nb, Eigen::OuterStride<>(stride));
}

// Phase B of Evaluate for one block: f and, if grad, ∇ₓf.
template <typename T>
void EvaluateBlock(const FieldShape& shape, const Network<T>& net, const Workspace<T>& ws,
                   size_t p0, int nb, size_t stride, T* f, T* grad, BlockScratch<T>& s) {
  const T beta = static_cast<T>(shape.softplus_beta);
  const int hd = shape.hidden;
  const int e_total = shape.levels * shape.features;
  FillInputs(shape, ws, p0, nb, stride, s.inputs);
  s.z.noalias() = net.w1 * s.inputs;
  s.h.resize(hd, nb);
  if (grad) s.rho.resize(hd, nb);
  if (grad) {
    ActivateImpl<T, true, true, false>(shape.activation, beta, hd, nb, s.z.data(), net.b1.data(),
                                       s.h.data(), s.rho.data(), nullptr);
  } else {
    ActivateImpl<T, true, false, false>(shape.activation, beta, hd, nb, s.z.data(), net.b1.data(),
                                        s.h.data(), nullptr, nullptr);
  }
  if (grad) s.rho.array().colwise() *= net.w2.array();
  if (f) {
    for (int p = 0; p < nb; ++p) f[p] = net.w2.dot(s.h.col(p)) + net.b2;
  }
  if (!grad) return;
  // ∇ₓf = Jᵀμ, accumulated input by input over the block's points (rows of μ and of the
  // chunk's J are contiguous in the points, so the inner loop vectorises).
  s.mu_rows.noalias() = net.w1.transpose() * s.rho;
  s.grad_rows.resize(3, nb);
  for (int a = 0; a < 3; ++a) {
    T* g = s.grad_rows.row(a).data();
    const T* mu = s.mu_rows.row(a).data();
    for (int p = 0; p < nb; ++p) g[p] = mu[p] * 2 * net.inv_extent[a];
    for (int k = 0; k < e_total; ++k) {
      const T* jac = ws.jac.data() + (static_cast<size_t>(a) * e_total + k) * stride + p0;
      const T* mu_k = s.mu_rows.row(3 + k).data();
      for (int p = 0; p < nb; ++p) g[p] += mu_k[p] * jac[p];
    }
  }
  for (int p = 0; p < nb; ++p) {
    for (int a = 0; a < 3; ++a) grad[3 * p + a] = s.grad_rows(a, p);
  }
}

// f and optionally ∇ₓf (grad may be null; f may be null). keep_batch (with grad): encode the
// batch as one chunk and keep it in ws for a Backward of the same points, which then reads
// no table entry (the corners of each point are fetched once per training pass).
template <typename T>
void Evaluate(const FieldShape& shape, const SceneBox& box, const FieldParams<T>& params,
              const T* points, size_t n, T* f, T* grad, int threads, Workspace<T>& ws,
              bool keep_batch = false) {
  ws.saved_points = nullptr;
  ws.saved_count = 0;
  if (n == 0 || (!f && !grad)) return;
  keep_batch = keep_batch && grad;
  const Network<T> net(shape, box, params.mlp);
  const size_t stride = keep_batch ? n : std::min(n, kChunkPoints);
  const size_t e_total = static_cast<size_t>(shape.levels) * shape.features;
  ws.unit.resize(3 * stride);
  ws.centred.resize(3 * stride);
  ws.slope.resize(3 * stride);
  ws.enc.resize(e_total * stride);
  if (grad) ws.jac.resize(3 * e_total * stride);
  const EncodingMode mode = grad ? EncodingMode::kJacobian : EncodingMode::kValue;
#pragma omp parallel num_threads(ResolveThreads(threads))
  {
    SerialEigen();
    BlockScratch<T> scratch;
    for (size_t c0 = 0; c0 < n; c0 += stride) {
      const size_t count = std::min(stride, n - c0);
      PrepareChunk(net, points + 3 * c0, static_cast<const T*>(nullptr), count, stride, ws);
      for (int l = 0; l < shape.levels; ++l)
        EncodeLevel(shape, l, params.table, mode, count, stride, ws);
#pragma omp barrier
      const int blocks = static_cast<int>((count + kBlockPoints - 1) / kBlockPoints);
#pragma omp for schedule(static)
      for (int b = 0; b < blocks; ++b) {
        const size_t p0 = static_cast<size_t>(b) * kBlockPoints;
        const int nb = static_cast<int>(std::min<size_t>(kBlockPoints, count - p0));
        EvaluateBlock(shape, net, ws, p0, nb, stride, f ? f + c0 + p0 : nullptr,
                      grad ? grad + 3 * (c0 + p0) : nullptr, scratch);
      }
    }
  }
  if (keep_batch) {
    ws.saved_points = points;
    ws.saved_count = n;
  }
}

// The kept batch's ∂u/∂x times b in ws.slope, as phase C of Backward reads it.
template <typename T>
void ReuseSavedBatch(const T* dl_dgrad, size_t count, Workspace<T>& ws) {
  if (!dl_dgrad) return;
#pragma omp for schedule(static)
  for (size_t p = 0; p < count; ++p) {
    for (int a = 0; a < 3; ++a) ws.slope[a * count + p] *= dl_dgrad[3 * p + a];
  }
}

// Phase B of Backward for one block: the MLP's gradients into `partial` (overwritten), and
// W₁ᵀδ, μ = W₁ᵀρ of the encoding inputs into ws.enc, ws.jac (overwriting enc and J b).
template <typename T>
void BackwardBlock(const FieldShape& shape, const Network<T>& net, Workspace<T>& ws, size_t p0,
                   int nb, size_t stride, const T* dl_df, const T* dl_dgrad, bool saved_batch,
                   T* partial, BlockScratch<T>& s) {
  const T beta = static_cast<T>(shape.softplus_beta);
  const int hd = shape.hidden, in = shape.inputs;
  const int e_total = shape.levels * shape.features;
  FillInputs(shape, ws, p0, nb, stride, s.inputs);
  s.z.noalias() = net.w1 * s.inputs;
  if (dl_dgrad) {
    s.jb.resize(in, nb);
    s.b_rows.resize(3, nb);
    for (int a = 0; a < 3; ++a) {
      for (int p = 0; p < nb; ++p) {
        s.b_rows(a, p) = dl_dgrad[3 * p + a];
        s.jb(a, p) = s.b_rows(a, p) * 2 * net.inv_extent[a];
      }
    }
    if (saved_batch) {
      // The kept batch has J (3 rows per feature), not J b: contract it with b here, where
      // the block's rows are in cache.
      const T* b0 = s.b_rows.row(0).data();
      const T* b1 = s.b_rows.row(1).data();
      const T* b2 = s.b_rows.row(2).data();
      for (int k = 0; k < e_total; ++k) {
        const T* j0 = ws.jac.data() + static_cast<size_t>(k) * stride + p0;
        const T* j1 = j0 + static_cast<size_t>(e_total) * stride;
        const T* j2 = j1 + static_cast<size_t>(e_total) * stride;
        T* out = s.jb.row(3 + k).data();
        for (int p = 0; p < nb; ++p) out[p] = b0[p] * j0[p] + b1[p] * j1[p] + b2[p] * j2[p];
      }
    } else {
      s.jb.bottomRows(e_total) =
          ConstRowsMap<T>(ws.jac.data() + p0, e_total, nb, Eigen::OuterStride<>(stride));
    }
    s.zeta.noalias() = net.w1 * s.jb;
  } else {
    s.zeta.setZero(hd, nb);
  }
  s.h.resize(hd, nb);
  s.d1.resize(hd, nb);
  s.d2.resize(hd, nb);
  ActivateImpl<T, true, true, true>(shape.activation, beta, hd, nb, s.z.data(), net.b1.data(),
                                    s.h.data(), s.d1.data(), s.d2.data());
  s.rho.resize(hd, nb);
  s.delta.resize(hd, nb);
  for (int p = 0; p < nb; ++p) {
    const T a = dl_df ? dl_df[p] : T(0);
    for (int j = 0; j < hd; ++j) {
      const T d1 = s.d1(j, p), zeta = s.zeta(j, p);
      s.rho(j, p) = net.w2[j] * d1;
      s.delta(j, p) = net.w2[j] * (a * d1 + s.d2(j, p) * zeta);
      s.d1(j, p) = d1 * zeta;  // σ'(z) ⊙ ζ, for dL/dw₂
    }
  }
  Eigen::Map<Matrix<T>> dw1(partial, hd, in);
  dw1.noalias() = s.delta * s.inputs.transpose();
  if (dl_dgrad) dw1.noalias() += s.rho * s.jb.transpose();
  // Plain loops, summing in point order, where Eigen's reductions would split the sum
  // depending on the alignment of `partial` (an address that differs from run to run),
  // which would make the rounding, and so the results, differ between runs.
  T* db1 = partial + hd * in;
  T* dw2 = db1 + hd;
  std::fill(db1, db1 + 2 * hd, T(0));
  T a_sum = 0;
  for (int p = 0; p < nb; ++p) {
    const T a = dl_df ? dl_df[p] : T(0);
    a_sum += a;
    for (int j = 0; j < hd; ++j) {
      db1[j] += s.delta(j, p);
      dw2[j] += s.d1(j, p) + s.h(j, p) * a;
    }
  }
  partial[hd * in + 2 * hd] = a_sum;
  RowsMap<T>(ws.enc.data() + p0, e_total, nb, Eigen::OuterStride<>(stride)).noalias() =
      net.w1.rightCols(e_total).transpose() * s.delta;
  RowsMap<T>(ws.jac.data() + p0, e_total, nb, Eigen::OuterStride<>(stride)).noalias() =
      net.w1.rightCols(e_total).transpose() * s.rho;
}

// Phase C for one level: dL/d(corner) = γ w_c + μ (b · ∂w_c/∂x) into the table gradient.
template <typename T, int NF, bool kWithGradLoss>
void ScatterLevelImpl(const FieldShape& shape, int l, const Workspace<T>& ws, size_t count,
                      size_t stride, const FieldGradients<T>& grads) {
  const GridLevel& level = shape.grid[l];
  const uint32_t mask = shape.table_size - 1;
  const T res = static_cast<T>(level.resolution);
  CellGroup<T> cells;
  for (size_t p0 = 0; p0 < count; p0 += kGroupPoints) {
    const int members = static_cast<int>(std::min<size_t>(kGroupPoints, count - p0));
    LocateGroup<T, true>(level, mask, ws.unit.data(), stride, p0, members, grads.table, NF, cells);
    for (int g = 0; g < members; ++g) {
      const size_t p = p0 + g;
      T w[8], dw[3][8];
      CornerWeights<T, kWithGradLoss>(cells.t[g], w, dw);
      T gamma[NF], mu[NF];
      for (int f = 0; f < NF; ++f) {
        const size_t k = static_cast<size_t>(l) * NF + f;
        gamma[f] = ws.enc[k * stride + p];
        mu[f] = ws.jac[k * stride + p];
      }
      const T bs[3] = {ws.slope[p] * res, ws.slope[stride + p] * res,
                       ws.slope[2 * stride + p] * res};
      for (int c = 0; c < 8; ++c) {
        const uint32_t row = cells.row[g][c];
        T* out = grads.table + static_cast<size_t>(row) * NF;
        if (kWithGradLoss) {
          const T beta = bs[0] * dw[0][c] + bs[1] * dw[1][c] + bs[2] * dw[2][c];
          for (int f = 0; f < NF; ++f) out[f] += gamma[f] * w[c] + mu[f] * beta;
        } else {
          for (int f = 0; f < NF; ++f) out[f] += gamma[f] * w[c];
        }
        grads.touched[row] = 1;
      }
    }
  }
}

template <typename T, int NF>
void ScatterLevelWithMode(const FieldShape& shape, int l, const Workspace<T>& ws, size_t count,
                          size_t stride, bool with_grad_loss, const FieldGradients<T>& grads) {
  if (with_grad_loss) return ScatterLevelImpl<T, NF, true>(shape, l, ws, count, stride, grads);
  ScatterLevelImpl<T, NF, false>(shape, l, ws, count, stride, grads);
}

template <typename T>
void ScatterLevel(const FieldShape& shape, int l, const Workspace<T>& ws, size_t count,
                  size_t stride, bool with_grad_loss, const FieldGradients<T>& grads) {
  switch (shape.features) {
    case 1:
      return ScatterLevelWithMode<T, 1>(shape, l, ws, count, stride, with_grad_loss, grads);
    case 2:
      return ScatterLevelWithMode<T, 2>(shape, l, ws, count, stride, with_grad_loss, grads);
    case 4:
      return ScatterLevelWithMode<T, 4>(shape, l, ws, count, stride, with_grad_loss, grads);
    default:
      return ScatterLevelWithMode<T, 8>(shape, l, ws, count, stride, with_grad_loss, grads);
  }
}

// Adds the weight-normalisation backward of dL/d(W₁, b₁, w₂, b₂) to the "mlp" gradients:
// for W = g v/‖v‖, dL/dg = dL/dW · v/‖v‖ and dL/dv = (g/‖v‖)(dL/dW − (dL/dg) v/‖v‖).
template <typename T>
void WeightNormBackward(const FieldShape& shape, const T* mlp, const T* dweights, T* grad) {
  const int hd = shape.hidden, in = shape.inputs;
  auto row = [&](const T* v, const T* dw, int len, T gain, T* dv, T* dg) {
    T norm2 = 0;
    for (int k = 0; k < len; ++k) norm2 += v[k] * v[k];
    const T norm = std::sqrt(norm2);
    T g_grad = 0;
    for (int k = 0; k < len; ++k) g_grad += dw[k] * v[k] / norm;
    for (int k = 0; k < len; ++k) dv[k] += gain / norm * (dw[k] - g_grad * v[k] / norm);
    *dg += g_grad;
  };
  std::vector<T> dw_row(in);
  for (int j = 0; j < hd; ++j) {
    for (int k = 0; k < in; ++k) dw_row[k] = dweights[static_cast<size_t>(k) * hd + j];
    row(mlp + shape.v1 + static_cast<size_t>(j) * in, dw_row.data(), in, mlp[shape.g1 + j],
        grad + shape.v1 + static_cast<size_t>(j) * in, grad + shape.g1 + j);
    grad[shape.b1 + j] += dweights[hd * in + j];
  }
  row(mlp + shape.v2, dweights + hd * in + hd, hd, mlp[shape.g2], grad + shape.v2, grad + shape.g2);
  grad[shape.b2] += dweights[hd * in + 2 * hd];
}

// Accumulates dL/dΘ of L = Σ dl_df·f + dl_dgrad·∇ₓf (either may be null: zero). If ws
// holds the batch an Evaluate kept for these points, it is used (and consumed) instead of
// reading the table again.
template <typename T>
void Backward(const FieldShape& shape, const SceneBox& box, const FieldParams<T>& params,
              const T* points, size_t n, const T* dl_df, const T* dl_dgrad,
              const FieldGradients<T>& grads, int threads, Workspace<T>& ws) {
  const bool saved = n > 0 && ws.saved_points == points && ws.saved_count == n;
  ws.saved_points = nullptr;
  ws.saved_count = 0;
  if (n == 0 || (!dl_df && !dl_dgrad)) return;
  const Network<T> net(shape, box, params.mlp);
  const size_t stride = saved ? n : std::min(n, kChunkPoints);
  const size_t e_total = static_cast<size_t>(shape.levels) * shape.features;
  const size_t dweights_size = static_cast<size_t>(shape.hidden) * (shape.inputs + 2) + 1;
  const int max_blocks = static_cast<int>((stride + kBlockPoints - 1) / kBlockPoints);
  if (!saved) {
    ws.unit.resize(3 * stride);
    ws.centred.resize(3 * stride);
    ws.slope.resize(3 * stride);
    ws.enc.resize(e_total * stride);
    ws.jac.resize(e_total * stride);
  }
  ws.partials.resize(dweights_size * max_blocks);
  ws.dweights.assign(dweights_size, T(0));
  const EncodingMode mode = dl_dgrad ? EncodingMode::kJacobianTimesB : EncodingMode::kValue;
#pragma omp parallel num_threads(ResolveThreads(threads))
  {
    SerialEigen();
    BlockScratch<T> scratch;
    for (size_t c0 = 0; c0 < n; c0 += stride) {
      const size_t count = std::min(stride, n - c0);
      const T* chunk_dgrad = dl_dgrad ? dl_dgrad + 3 * c0 : nullptr;
      if (saved) {
        ReuseSavedBatch(chunk_dgrad, count, ws);
      } else {
        PrepareChunk(net, points + 3 * c0, chunk_dgrad, count, stride, ws);
        for (int l = 0; l < shape.levels; ++l)
          EncodeLevel(shape, l, params.table, mode, count, stride, ws);
#pragma omp barrier
      }
      const int blocks = static_cast<int>((count + kBlockPoints - 1) / kBlockPoints);
#pragma omp for schedule(static)
      for (int b = 0; b < blocks; ++b) {
        const size_t p0 = static_cast<size_t>(b) * kBlockPoints;
        const int nb = static_cast<int>(std::min<size_t>(kBlockPoints, count - p0));
        BackwardBlock(shape, net, ws, p0, nb, stride, dl_df ? dl_df + c0 + p0 : nullptr,
                      chunk_dgrad ? chunk_dgrad + 3 * p0 : nullptr, saved,
                      ws.partials.data() + b * dweights_size, scratch);
      }
#pragma omp for schedule(static, 1) nowait
      for (int l = 0; l < shape.levels; ++l)
        ScatterLevel(shape, l, ws, count, stride, dl_dgrad != nullptr, grads);
#pragma omp for schedule(static)
      for (size_t i = 0; i < dweights_size; ++i) {
        T sum = ws.dweights[i];
        for (int b = 0; b < blocks; ++b) sum += ws.partials[b * dweights_size + i];
        ws.dweights[i] = sum;
      }
    }
  }
  WeightNormBackward(shape, params.mlp, ws.dweights.data(), grads.mlp);
}

}  // namespace semfield::field_internal
