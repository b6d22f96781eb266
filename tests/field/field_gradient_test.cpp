// Derivative checks of the fused field kernels against central finite differences in
// float64, on random parameters (not the initialisation, whose encoding weights are zero),
// and equivalence of the float32 production path with the float64 one.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/field/field_kernel.h"
#include "semfield/field/sdf_field.h"

namespace semfield {
namespace {

using field_internal::FieldShape;

// A small grid with both kinds of level: resolutions 4, 8, 16, 32 with T = 2^12, so levels
// 0 and 1 are dense ((4 + 1)³, (8 + 1)³ ≤ 4096) and levels 2 and 3 hashed.
FieldOptions SmallOptions(Activation activation = Activation::kSoftplus) {
  FieldOptions o;
  o.levels = 4;
  o.log2_table_size = 12;
  o.base_resolution = 4;
  o.per_level_scale = 2.0;
  o.hidden = 16;
  o.activation = activation;
  return o;
}

// Training-coordinate box of SPEC §3 (largest half-extent 5), not a cube, so that the
// per-axis 1/extent of the chain rule is exercised.
const SceneBox kBox{{-5.0, -3.0, -2.0}, {5.0, 4.0, 1.0}};

// The float64 instance of the kernels with its own parameters.
struct DoubleField {
  FieldShape shape;
  SceneBox box;
  std::vector<double> table, mlp;
  field_internal::Workspace<double> ws;

  DoubleField(const FieldOptions& options, const SceneBox& b)
      : shape(field_internal::MakeShape(options)), box(b) {
    table.resize(shape.table_rows * shape.features);
    mlp.resize(shape.mlp_size);
  }
  // Random parameters that put the hidden units both in softplus' curved region (|βz| ≲ 3)
  // and in its linear tails, and make every encoding feature matter.
  void Randomise(uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    for (double& e : table) e = 0.5 * u(rng);
    for (double& w : mlp) w = u(rng);
    for (int j = 0; j < shape.hidden; ++j) {
      mlp[shape.g1 + j] = 0.03 + 0.1 * std::abs(u(rng));
      mlp[shape.b1 + j] = 0.02 * u(rng);
    }
    mlp[shape.g2] = 1.0 + 0.5 * u(rng);
  }
  void Eval(const std::vector<double>& points, std::vector<double>* f, std::vector<double>* g) {
    const size_t n = points.size() / 3;
    if (f) f->assign(n, 0.0);
    if (g) g->assign(3 * n, 0.0);
    field_internal::Evaluate<double>(shape, box, {table.data(), mlp.data()}, points.data(), n,
                                     f ? f->data() : nullptr, g ? g->data() : nullptr, 1, ws);
  }
  double Loss(const std::vector<double>& points, const std::vector<double>& a,
              const std::vector<double>& b) {
    std::vector<double> f, g;
    Eval(points, &f, &g);
    double loss = 0;
    for (size_t i = 0; i < f.size(); ++i) loss += a[i] * f[i];
    for (size_t i = 0; i < g.size(); ++i) loss += b[i] * g[i];
    return loss;
  }
};

std::vector<double> RandomPoints(int n, uint64_t seed, double outside = 0.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-outside, 1 + outside);
  std::vector<double> p;
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) p.push_back(kBox.lo[a] + u(rng) * (kBox.hi[a] - kBox.lo[a]));
  }
  return p;
}

// Points with one coordinate exactly on a cell face of some level (and on the box faces).
std::vector<double> BoundaryPoints(const FieldShape& shape, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> p;
  for (int i = 0; i < n; ++i) {
    double unit[3] = {u(rng), u(rng), u(rng)};
    const int res = shape.grid[i % shape.levels].resolution;
    const int axis = i % 3;
    unit[axis] = static_cast<double>((i * 7) % (res + 1)) / res;  // includes 0 and 1
    for (int a = 0; a < 3; ++a) p.push_back(kBox.lo[a] + unit[a] * (kBox.hi[a] - kBox.lo[a]));
  }
  return p;
}

// |analytic − numeric| ≤ tol·(|numeric| + scale), scale the RMS of the numeric values, so
// that components that happen to be near zero are judged on the scale of the whole set.
double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

// max |a − b| / (|b| + RMS(b)) over the components.
template <typename A>
double MaxRelativeError(const A& a, const std::vector<double>& b) {
  const double scale = Rms(b);
  double worst = 0;
  for (size_t i = 0; i < b.size(); ++i)
    worst = std::max(worst, std::abs(a[i] - b[i]) / (std::abs(b[i]) + scale));
  return worst;
}

// RMS(a − b) / RMS(b).
template <typename A>
double RmsRelativeError(const A& a, const std::vector<double>& b) {
  double num = 0;
  for (size_t i = 0; i < b.size(); ++i) num += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(num / b.size()) / Rms(b);
}

TEST(FieldShape, DenseAndHashedLevelsOfTheSpecGrid) {
  const FieldShape shape = field_internal::MakeShape(FieldOptions{});
  ASSERT_EQ(shape.levels, 16);
  EXPECT_EQ(shape.inputs, 35);
  EXPECT_EQ(shape.grid[0].resolution, 32);
  EXPECT_EQ(shape.grid[15].resolution, 2048);
  int dense = 0;
  for (const auto& level : shape.grid) dense += level.dense;
  EXPECT_EQ(dense, 4);  // 33³ … 74³ fit in 2^19 entries, 98³ does not
  EXPECT_EQ(shape.grid[0].rows, 33u * 33 * 33);
  EXPECT_EQ(shape.grid[4].rows, 1u << 19);
  EXPECT_EQ(shape.mlp_size, 64u * 35 + 64 + 64 + 64 + 1 + 1);
  // SPEC §4's hash, by hand: (3 ⊕ 5·2654435761 ⊕ 7·805459861) mod 2^19.
  const uint32_t expected = (3u ^ static_cast<uint32_t>(5ull * 2654435761ull) ^
                             static_cast<uint32_t>(7ull * 805459861ull)) &
                            ((1u << 19) - 1);
  EXPECT_EQ(field_internal::SpatialHash(3, 5, 7, (1u << 19) - 1), expected);
}

// The float path's branch-free exp and log1p (field_kernel.h) against libm in double.
TEST(FieldActivation, FastExpAndLog1pAreAccurate) {
  double exp_error = 0, log_error = 0;
  for (int i = 0; i <= 200000; ++i) {
    const float y = -87.0f * i / 200000;
    exp_error =
        std::max(exp_error, std::abs(field_internal::ExpNonPositive(y) / std::exp(double(y)) - 1));
    const float e = static_cast<float>(i) / 200000;
    if (e > 0)
      log_error =
          std::max(log_error, std::abs(field_internal::Log1pUnit(e) / std::log1p(double(e)) - 1));
  }
  EXPECT_LT(exp_error, 3e-7);
  EXPECT_LT(log_error, 3e-7);
  EXPECT_GT(field_internal::ExpNonPositive(-1000.0f), 0.0f);  // clamped, not garbage
  EXPECT_LT(field_internal::ExpNonPositive(-1000.0f), 1e-37f);
}

TEST(FieldOptions, CheckRejectsBadSettings) {
  FieldOptions o;
  EXPECT_NO_THROW(o.Check());
  o.features = 3;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.log2_table_size = 30;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.softplus_beta = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.per_level_scale = 0.5;
  EXPECT_THROW(o.Check(), InputError);
}

// ∂f/∂x against central differences at random points, inside and outside the box.
TEST(FieldGradient, SpatialGradientMatchesFiniteDifferences) {
  for (Activation act : {Activation::kSoftplus, Activation::kRelu}) {
    DoubleField field(SmallOptions(act), kBox);
    field.Randomise(11);
    const std::vector<double> points = RandomPoints(64, 12, /*outside=*/0.2);
    std::vector<double> f, g;
    field.Eval(points, &f, &g);
    const double h = 1e-6;
    std::vector<double> numeric(g.size());
    for (size_t i = 0; i < points.size(); ++i) {
      std::vector<double> plus = points, minus = points;
      plus[i] += h;
      minus[i] -= h;
      std::vector<double> fp, fm;
      field.Eval(plus, &fp, nullptr);
      field.Eval(minus, &fm, nullptr);
      numeric[i] = (fp[i / 3] - fm[i / 3]) / (2 * h);
    }
    const double scale = Rms(numeric);
    ASSERT_GT(scale, 1e-3);
    for (size_t i = 0; i < g.size(); ++i)
      EXPECT_NEAR(g[i], numeric[i], 1e-6 * (std::abs(numeric[i]) + scale)) << "component " << i;
  }
}

// On a cell face the trilinear encoding has a kink: the gradient must be that of one of the
// two cells, i.e. match a one-sided (second-order) difference on one side.
TEST(FieldGradient, SpatialGradientOnCellBoundariesIsOneSided) {
  DoubleField field(SmallOptions(), kBox);
  field.Randomise(21);
  const std::vector<double> points = BoundaryPoints(field.shape, 48, 22);
  std::vector<double> f, g;
  field.Eval(points, &f, &g);
  const double h = 1e-6;
  auto at = [&](size_t i, double dx) {
    std::vector<double> p = points;
    p[i] += dx;
    std::vector<double> fv;
    field.Eval(p, &fv, nullptr);
    return fv[i / 3];
  };
  for (size_t i = 0; i < points.size(); ++i) {
    const double f0 = f[i / 3];
    const double right = (-3 * f0 + 4 * at(i, h) - at(i, 2 * h)) / (2 * h);
    const double left = (3 * f0 - 4 * at(i, -h) + at(i, -2 * h)) / (2 * h);
    const double tol = 1e-5 * (std::abs(g[i]) + 1.0);
    EXPECT_TRUE(std::abs(g[i] - right) < tol || std::abs(g[i] - left) < tol)
        << "component " << i << ": analytic " << g[i] << ", right " << right << ", left " << left;
  }
}

// ∂(∇ₓf)/∂x: the Jacobian of the analytic gradient (by central differences of ∇ₓf) is the
// Hessian of f: it matches second differences of f and is symmetric. This checks the
// gradient's own spatial derivative, softplus' curvature included.
TEST(FieldGradient, GradientJacobianIsTheHessian) {
  DoubleField field(SmallOptions(), kBox);
  field.Randomise(31);
  const std::vector<double> points = RandomPoints(24, 32);
  const double h = 1e-6, h2 = 1e-4;
  auto eval = [&](const std::vector<double>& p, std::vector<double>* f, std::vector<double>* g) {
    field.Eval(p, f, g);
  };
  std::vector<double> from_gradient, from_values;
  for (int j = 0; j < 3; ++j) {
    std::vector<double> plus = points, minus = points;
    for (size_t p = 0; p < points.size() / 3; ++p) {
      plus[3 * p + j] += h;
      minus[3 * p + j] -= h;
    }
    std::vector<double> gp, gm;
    eval(plus, nullptr, &gp);
    eval(minus, nullptr, &gm);
    for (int i = 0; i < 3; ++i) {
      std::vector<double> pp = points, pm = points, mp = points, mm = points;
      for (size_t p = 0; p < points.size() / 3; ++p) {
        pp[3 * p + i] += h2, pp[3 * p + j] += h2;
        pm[3 * p + i] += h2, pm[3 * p + j] -= h2;
        mp[3 * p + i] -= h2, mp[3 * p + j] += h2;
        mm[3 * p + i] -= h2, mm[3 * p + j] -= h2;
      }
      std::vector<double> fpp, fpm, fmp, fmm;
      eval(pp, &fpp, nullptr);
      eval(pm, &fpm, nullptr);
      eval(mp, &fmp, nullptr);
      eval(mm, &fmm, nullptr);
      for (size_t p = 0; p < points.size() / 3; ++p) {
        from_gradient.push_back((gp[3 * p + i] - gm[3 * p + i]) / (2 * h));
        from_values.push_back((fpp[p] - fpm[p] - fmp[p] + fmm[p]) / (4 * h2 * h2));
      }
    }
  }
  const double scale = Rms(from_values);
  ASSERT_GT(scale, 1e-2);
  const size_t np = points.size() / 3;
  for (size_t k = 0; k < from_gradient.size(); ++k)
    EXPECT_NEAR(from_gradient[k], from_values[k], 1e-3 * (std::abs(from_values[k]) + scale));
  for (size_t p = 0; p < np; ++p) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < i; ++j) {
        const double hij = from_gradient[(j * 3 + i) * np + p];
        const double hji = from_gradient[(i * 3 + j) * np + p];
        EXPECT_NEAR(hij, hji, 1e-5 * (std::abs(hij) + scale));
      }
    }
  }
}

// dL/dΘ for L = Σ a·f + b·∇ₓf against central differences over every MLP parameter (weights,
// biases, weight-norm gains) and every table entry the points reach, at random and at
// cell-boundary points, on dense and hashed levels.
TEST(FieldGradient, ParameterGradientsMatchFiniteDifferences) {
  for (Activation act : {Activation::kSoftplus, Activation::kRelu}) {
    DoubleField field(SmallOptions(act), kBox);
    field.Randomise(41);
    std::vector<double> points = RandomPoints(24, 42, 0.1);
    const std::vector<double> edge = BoundaryPoints(field.shape, 12, 43);
    points.insert(points.end(), edge.begin(), edge.end());
    const size_t n = points.size() / 3;
    std::mt19937_64 rng(44);
    std::normal_distribution<double> normal;
    std::vector<double> a(n), b(3 * n);
    for (double& v : a) v = normal(rng);
    for (double& v : b) v = normal(rng);

    std::vector<double> table_grad(field.table.size(), 0.0), mlp_grad(field.mlp.size(), 0.0);
    std::vector<uint8_t> touched(field.shape.table_rows, 0);
    field_internal::Backward<double>(
        field.shape, field.box, {field.table.data(), field.mlp.data()}, points.data(), n, a.data(),
        b.data(), {table_grad.data(), touched.data(), mlp_grad.data()}, 1, field.ws);

    const double h = 1e-6;
    auto numeric = [&](std::vector<double>& params, size_t i) {
      const double saved = params[i];
      params[i] = saved + h;
      const double lp = field.Loss(points, a, b);
      params[i] = saved - h;
      const double lm = field.Loss(points, a, b);
      params[i] = saved;
      return (lp - lm) / (2 * h);
    };
    std::vector<double> mlp_numeric(field.mlp.size());
    for (size_t i = 0; i < field.mlp.size(); ++i) mlp_numeric[i] = numeric(field.mlp, i);
    const double mlp_scale = Rms(mlp_numeric);
    for (size_t i = 0; i < field.mlp.size(); ++i)
      EXPECT_NEAR(mlp_grad[i], mlp_numeric[i], 1e-6 * (std::abs(mlp_numeric[i]) + mlp_scale))
          << "mlp parameter " << i;

    std::vector<size_t> reached;
    std::vector<double> table_numeric;
    int hashed_rows = 0;
    for (size_t row = 0; row < touched.size(); ++row) {
      if (!touched[row]) {
        for (int f = 0; f < field.shape.features; ++f)
          EXPECT_EQ(table_grad[row * field.shape.features + f], 0.0);
        continue;
      }
      hashed_rows += row >= field.shape.grid[2].first_row;
      for (int f = 0; f < field.shape.features; ++f) {
        reached.push_back(row * field.shape.features + f);
        table_numeric.push_back(numeric(field.table, reached.back()));
      }
    }
    EXPECT_GT(hashed_rows, 100);
    const double table_scale = Rms(table_numeric);
    for (size_t k = 0; k < reached.size(); ++k)
      EXPECT_NEAR(table_grad[reached[k]], table_numeric[k],
                  1e-6 * (std::abs(table_numeric[k]) + table_scale))
          << "table entry " << reached[k];
  }
}

// Null outputs and inputs: nothing is computed that was not asked for, and a null
// derivative means zero.
TEST(FieldGradient, NullArgumentsMeanNotAskedOrZero) {
  DoubleField field(SmallOptions(), kBox);
  field.Randomise(51);
  const std::vector<double> points = RandomPoints(300, 52);
  const size_t n = points.size() / 3;
  std::vector<double> f1, f2, g;
  field.Eval(points, &f1, nullptr);
  field.Eval(points, &f2, &g);
  EXPECT_EQ(f1, f2);
  std::vector<double> a(n, 0.3), zeros(3 * n, 0.0);
  auto backward = [&](const double* dl_df, const double* dl_dgrad) {
    std::vector<double> tg(field.table.size(), 0.0), mg(field.mlp.size(), 0.0);
    std::vector<uint8_t> touched(field.shape.table_rows, 0);
    field_internal::Backward<double>(field.shape, field.box, {field.table.data(), field.mlp.data()},
                                     points.data(), n, dl_df, dl_dgrad,
                                     {tg.data(), touched.data(), mg.data()}, 1, field.ws);
    tg.insert(tg.end(), mg.begin(), mg.end());
    return tg;
  };
  const std::vector<double> with_zero = backward(a.data(), zeros.data());
  const std::vector<double> with_null = backward(a.data(), nullptr);
  ASSERT_EQ(with_zero.size(), with_null.size());
  for (size_t i = 0; i < with_zero.size(); ++i) EXPECT_NEAR(with_zero[i], with_null[i], 1e-15);
}

// The float32 field (the production path, SPEC-sized: 16 levels, 2^19 rows, 12 hashed
// levels) against the float64 kernels on the same parameters.
TEST(FieldPrecision, Float32PathMatchesFloat64) {
  FieldScratch scratch;
  const FieldOptions options;
  ParameterStore store;
  SdfField field(options, kBox, store);
  DoubleField reference(options, kBox);
  reference.Randomise(61);
  auto table = store.values(field.hash_grid_group());
  auto mlp = store.values(field.mlp_group());
  for (size_t i = 0; i < table.size(); ++i) table[i] = static_cast<float>(reference.table[i]);
  for (size_t i = 0; i < mlp.size(); ++i) mlp[i] = static_cast<float>(reference.mlp[i]);
  for (size_t i = 0; i < table.size(); ++i) reference.table[i] = table[i];
  for (size_t i = 0; i < mlp.size(); ++i) reference.mlp[i] = mlp[i];

  // Points within 1e−3 of a cell face at some level are left out: there the float and double
  // mappings may pick neighbouring cells, whose gradients differ by the kink.
  std::vector<double> points;
  {
    const std::vector<double> candidates = RandomPoints(6000, 62, 0.05);
    for (size_t p = 0; p < candidates.size(); p += 3) {
      bool near_face = false;
      for (int a = 0; a < 3; ++a) {
        const double u =
            std::clamp((candidates[p + a] - kBox.lo[a]) / (kBox.hi[a] - kBox.lo[a]), 0.0, 1.0);
        for (const auto& level : reference.shape.grid) {
          const double t = u * level.resolution - std::floor(u * level.resolution);
          near_face |= t < 1e-3 || t > 1 - 1e-3;
        }
      }
      if (!near_face) points.insert(points.end(), &candidates[p], &candidates[p] + 3);
    }
  }
  const size_t n = points.size() / 3;
  ASSERT_GT(n, 4000u);
  std::vector<float> points_f(points.begin(), points.end());
  std::vector<double> points_d(points_f.begin(), points_f.end());
  std::vector<float> f(n), g(3 * n);
  field.ForwardWithGradient(points_f.data(), n, f.data(), g.data(), scratch);
  std::vector<double> fd, gd;
  reference.Eval(points_d, &fd, &gd);
  // Bounds: float32 resolves u ∈ [0, 1] to 2^−24, i.e. the position in a cell of the finest
  // level (2048 cells) to 2048·2^−24 ≈ 1.2e−4, and the finest levels dominate ∇ₓf (∂t/∂x
  // grows with the resolution), so ∇ₓf and dL/dΘ get wider bounds than f, and the worst case
  // (a single component, such as one table entry) wider ones than the RMS.
  EXPECT_LT(MaxRelativeError(f, fd), 1e-4);
  EXPECT_LT(MaxRelativeError(g, gd), 5e-3);
  EXPECT_LT(RmsRelativeError(f, fd), 1e-5);
  EXPECT_LT(RmsRelativeError(g, gd), 5e-4);

  std::mt19937_64 rng(63);
  std::normal_distribution<double> normal;
  std::vector<float> a(n), b(3 * n);
  for (float& v : a) v = static_cast<float>(normal(rng));
  for (float& v : b) v = static_cast<float>(normal(rng));
  std::vector<double> ad(a.begin(), a.end()), bd(b.begin(), b.end());
  field.Backward(points_f.data(), n, a.data(), b.data());
  std::vector<double> tg(reference.table.size(), 0.0), mg(reference.mlp.size(), 0.0);
  std::vector<uint8_t> touched(reference.shape.table_rows, 0);
  field_internal::Backward<double>(
      reference.shape, kBox, {reference.table.data(), reference.mlp.data()}, points_d.data(), n,
      ad.data(), bd.data(), {tg.data(), touched.data(), mg.data()}, 2, reference.ws);
  const auto table_grad = store.gradients(field.hash_grid_group());
  const auto mlp_grad = store.gradients(field.mlp_group());
  const auto flags = store.touched_rows(field.hash_grid_group());
  ASSERT_EQ(std::memcmp(flags.data(), touched.data(), touched.size()), 0);
  EXPECT_LT(MaxRelativeError(table_grad, tg), 3e-2);
  EXPECT_LT(MaxRelativeError(mlp_grad, mg), 5e-3);
  EXPECT_LT(RmsRelativeError(table_grad, tg), 5e-4);
  EXPECT_LT(RmsRelativeError(mlp_grad, mg), 5e-4);
}

// Results do not depend on the thread count, bit for bit (see sdf_field.h for why), over
// several chunks with a ragged last block.
TEST(FieldThreads, ResultsAreBitwiseIndependentOfThreadCount) {
  FieldScratch scratch;
  const std::vector<double> pd = RandomPoints(40000 + 77, 71, 0.05);
  const std::vector<float> points(pd.begin(), pd.end());
  const size_t n = points.size() / 3;
  std::mt19937_64 rng(72);
  std::normal_distribution<float> normal;
  std::vector<float> a(n), b(3 * n);
  for (float& v : a) v = normal(rng);
  for (float& v : b) v = normal(rng);
  struct Result {
    std::vector<float> f, g, table_grad, mlp_grad;
  };
  auto run = [&](int threads, bool keep_batch) {
    FieldOptions options;
    options.log2_table_size = 14;
    options.threads = threads;
    ParameterStore store;
    SdfField field(options, kBox, store);
    // Make the encoding matter (the initialisation ignores it).
    std::mt19937_64 prng(73);
    std::uniform_real_distribution<float> u(-0.5f, 0.5f);
    for (float& v : store.values(field.mlp_group())) v += u(prng);
    for (float& v : store.values(field.hash_grid_group())) v = u(prng);
    Result r;
    r.f.resize(n);
    r.g.resize(3 * n);
    if (keep_batch) {
      FieldBatch batch;
      field.ForwardForTraining(points.data(), n, r.f.data(), r.g.data(), batch);
      field.Backward(batch, a.data(), b.data());
    } else {
      field.ForwardWithGradient(points.data(), n, r.f.data(), r.g.data(), scratch);
      field.Backward(points.data(), n, a.data(), b.data());
    }
    const auto tg = store.gradients(field.hash_grid_group());
    const auto mg = store.gradients(field.mlp_group());
    r.table_grad.assign(tg.begin(), tg.end());
    r.mlp_grad.assign(mg.begin(), mg.end());
    return r;
  };
  for (bool keep_batch : {false, true}) {
    const Result one = run(1, keep_batch);
    for (int threads : {2, 3}) {
      const Result many = run(threads, keep_batch);
      SCOPED_TRACE(testing::Message() << "threads " << threads << " keep " << keep_batch);
      EXPECT_EQ(std::memcmp(one.f.data(), many.f.data(), n * sizeof(float)), 0);
      EXPECT_EQ(std::memcmp(one.g.data(), many.g.data(), 3 * n * sizeof(float)), 0);
      EXPECT_EQ(std::memcmp(one.table_grad.data(), many.table_grad.data(),
                            one.table_grad.size() * sizeof(float)),
                0);
      EXPECT_EQ(std::memcmp(one.mlp_grad.data(), many.mlp_grad.data(),
                            one.mlp_grad.size() * sizeof(float)),
                0);
    }
  }
}

// ForwardForTraining + Backward (the kept batch: no second table read) computes what
// ForwardWithGradient + Backward does: f and ∇ₓf bit for bit, gradients up to the rounding
// of contracting J with dL/d∇ₓf in another order.
TEST(FieldTraining, KeptBatchGivesTheSameGradients) {
  FieldScratch scratch;
  const std::vector<double> pd = RandomPoints(20000, 81, 0.05);
  const std::vector<float> points(pd.begin(), pd.end());
  const size_t n = points.size() / 3;
  std::mt19937_64 rng(82);
  std::normal_distribution<float> normal;
  std::vector<float> a(n), b(3 * n);
  for (float& v : a) v = normal(rng);
  for (float& v : b) v = normal(rng);
  FieldOptions options;
  options.log2_table_size = 14;
  ParameterStore store;
  SdfField field(options, kBox, store);
  for (float& v : store.values(field.mlp_group())) v += 0.3f * normal(rng);
  for (float& v : store.values(field.hash_grid_group())) v = 0.3f * normal(rng);
  std::vector<float> f1(n), g1(3 * n), f2(n), g2(3 * n);
  field.ForwardWithGradient(points.data(), n, f1.data(), g1.data(), scratch);
  field.Backward(points.data(), n, a.data(), b.data());
  const auto tg = store.gradients(field.hash_grid_group());
  const auto mg = store.gradients(field.mlp_group());
  const std::vector<double> table_ref(tg.begin(), tg.end()), mlp_ref(mg.begin(), mg.end());
  store.ZeroGradients();
  FieldBatch batch;
  field.ForwardForTraining(points.data(), n, f2.data(), g2.data(), batch);
  EXPECT_EQ(batch.size(), n);
  field.Backward(batch, a.data(), b.data());
  EXPECT_EQ(f1, f2);
  EXPECT_EQ(g1, g2);
  EXPECT_LT(RmsRelativeError(tg, table_ref), 1e-6);
  EXPECT_LT(RmsRelativeError(mg, mlp_ref), 1e-6);
  // The batch is consumed: a second Backward from it is a broken contract; the points alone
  // read the table again, with the same result.
  EXPECT_THROW(field.Backward(batch, a.data(), b.data()), std::logic_error);
  store.ZeroGradients();
  field.Backward(points.data(), n, a.data(), b.data());
  EXPECT_LT(RmsRelativeError(tg, table_ref), 1e-12);
  // A batch belongs to the field that filled it.
  ParameterStore other_store;
  SdfField other(options, kBox, other_store);
  field.ForwardForTraining(points.data(), n, f2.data(), g2.data(), batch);
  EXPECT_THROW(other.Backward(batch, a.data(), b.data()), std::logic_error);
}

}  // namespace
}  // namespace semfield
