// The field as a model: its initialisation, a small fit, and its behaviour outside the box.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/field/adam.h"
#include "semfield/field/sdf_field.h"

namespace semfield {
namespace {

const SceneBox kBox{{-5.0, -5.0, -5.0}, {5.0, 5.0, 5.0}};

// SPEC §4's geometric initialisation makes f ≈ ‖2u − 1‖ − 0.5: its zero level set is the
// sphere of radius 0.5 in the MLP's input coordinates 2u − 1. Checked with the real grid
// (16 levels, 2^19 rows).
TEST(FieldInit, ZeroLevelSetIsTheSphereOfTheGeometricInit) {
  FieldScratch scratch;
  ParameterStore store;
  FieldOptions options;
  options.seed = 3;
  SdfField field(options, kBox, store);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> normal;
  const int rays = 200;
  std::vector<float> dirs;
  for (int i = 0; i < rays; ++i) {
    Eigen::Vector3d d(normal(rng), normal(rng), normal(rng));
    d.normalize();
    for (int a = 0; a < 3; ++a) dirs.push_back(static_cast<float>(d[a]));
  }
  // Bisection on t ∈ [0, 1] (radius in 2u − 1 units) for all rays at once; x = 5·t·d.
  std::vector<double> lo(rays, 0.0), hi(rays, 1.0);
  std::vector<float> points(3 * rays), f(rays), grad(3 * rays);
  for (int i = 0; i < rays; ++i) points[3 * i] = points[3 * i + 1] = points[3 * i + 2] = 0;
  field.Forward(points.data(), rays, f.data(), scratch);
  for (int i = 0; i < rays; ++i) ASSERT_LT(f[i], 0.0f);
  for (int iter = 0; iter < 30; ++iter) {
    for (int i = 0; i < rays; ++i) {
      const double t = 0.5 * (lo[i] + hi[i]);
      for (int a = 0; a < 3; ++a) points[3 * i + a] = static_cast<float>(5 * t * dirs[3 * i + a]);
    }
    field.Forward(points.data(), rays, f.data(), scratch);
    for (int i = 0; i < rays; ++i) (f[i] < 0 ? lo[i] : hi[i]) = 0.5 * (lo[i] + hi[i]);
  }
  // 64 random hidden units approximate ‖2u − 1‖ only on average over directions (seed 3:
  // radii 0.33 to 0.79 between the 10th and 90th percentile), so the level set's mean radius
  // is what the initialisation fixes.
  double mean_radius = 0;
  for (double r : lo) mean_radius += r / rays;
  EXPECT_NEAR(mean_radius, 0.5, 0.05);
  // On that sphere the gradient points outwards.
  field.ForwardWithGradient(points.data(), rays, f.data(), grad.data(), scratch);
  double mean_cos = 0;
  for (int i = 0; i < rays; ++i) {
    const Eigen::Vector3f g(grad[3 * i], grad[3 * i + 1], grad[3 * i + 2]);
    const Eigen::Vector3f d(dirs[3 * i], dirs[3 * i + 1], dirs[3 * i + 2]);
    EXPECT_GT(g.normalized().dot(d), 0.3f);
    mean_cos += g.normalized().dot(d) / rays;
  }
  EXPECT_GT(mean_cos, 0.8);
}

// Outside the box the encoding is clamped: f stays continuous across the box face, and
// outside it varies only through the 2u − 1 input.
// The sizes a memory estimate uses, in closed form for the SPEC grid: levels of 32, 42, 55
// and 73 cells are dense ((n + 1)³ vertices ≤ 2^19), the other 12 hashed at 2^19 rows; the
// MLP has 64 × 35 weights, gains and biases for its hidden layer, 64 + 2 for its output.
TEST(FieldSize, SizeOfIsWhatTheFieldAllocates) {
  const FieldOptions options;
  const SdfField::Size size = SdfField::SizeOf(options);
  const std::size_t rows =
      33 * 33 * 33 + 43 * 43 * 43 + 56 * 56 * 56 + 74 * 74 * 74 + 12 * (1 << 19);
  EXPECT_EQ(size.table_rows, rows);
  EXPECT_EQ(size.parameters, 2 * rows + 64 * 35 + 3 * 64 + 2);
  EXPECT_EQ(size.training_bytes_per_point, (9 + 4 * 32) * sizeof(float));
  ParameterStore store;
  const SdfField field(options, kBox, store);
  EXPECT_EQ(store.size(), size.parameters);
  EXPECT_EQ(store.group(field.hash_grid_group()).rows(), size.table_rows);
}

TEST(FieldDomain, PointsOutsideTheBoxAreClampedForTheEncoding) {
  FieldScratch scratch;
  ParameterStore store;
  FieldOptions options;
  options.log2_table_size = 14;
  SdfField field(options, kBox, store);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  for (float& v : store.values(field.hash_grid_group())) v = u(rng);
  for (float& v : store.values(field.mlp_group())) v += 0.2f * u(rng);
  const float inside[3] = {5.0f, 1.0f, -2.0f};
  const float outside[3] = {5.0001f, 1.0f, -2.0f};
  float f_in, f_out, g_out[3];
  field.Forward(inside, 1, &f_in, scratch);
  field.ForwardWithGradient(outside, 1, &f_out, g_out, scratch);
  EXPECT_NEAR(f_in, f_out, 1e-3f);
  // Along x, beyond the face, only the xyz input moves f: its derivative is
  // Σⱼ w₂ⱼ σ'(zⱼ) W₁ⱼₓ · 2/extent, which matches a finite difference taken outside.
  const float further[3] = {5.01f, 1.0f, -2.0f};
  float f_further;
  field.Forward(further, 1, &f_further, scratch);
  EXPECT_NEAR(g_out[0], (f_further - f_out) / (5.01f - 5.0001f),
              0.05f * std::abs(g_out[0]) + 1e-3f);
}

// A few hundred AdamW steps regress f to the SDF of a box (half-sizes 3, 2, 1.5 training
// units) with an eikonal term; the initialisation is a sphere, so the fit must move.
TEST(FieldFit, AdamRegressesTheSdfOfABox) {
  FieldScratch scratch;
  ParameterStore store;
  FieldOptions options;
  options.log2_table_size = 15;
  options.seed = 7;
  SdfField field(options, kBox, store);
  AdamW adam;
  const Eigen::Vector3f half(3.0f, 2.0f, 1.5f);
  auto sdf = [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3f q = p.cwiseAbs() - half;
    return q.cwiseMax(0.0f).norm() + std::min(q.maxCoeff(), 0.0f);
  };
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::normal_distribution<float> near(0.0f, 0.3f);
  auto sample = [&](int n, std::vector<float>& points, std::vector<float>& target) {
    points.resize(3 * n);
    target.resize(n);
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3f p(u(rng), u(rng), u(rng));
      if (i % 2) {  // half of the samples near the surface, where the renderer needs f
        const Eigen::Vector3f q(std::clamp(p.x(), -3.f, 3.f), std::clamp(p.y(), -2.f, 2.f),
                                std::clamp(p.z(), -1.5f, 1.5f));
        p = q + Eigen::Vector3f(near(rng), near(rng), near(rng));
      }
      for (int a = 0; a < 3; ++a) points[3 * i + a] = p[a];
      target[i] = sdf(p);
    }
  };
  std::vector<float> test_points, test_target;
  sample(4000, test_points, test_target);
  auto near_surface_error = [&] {
    std::vector<float> f(test_target.size());
    field.Forward(test_points.data(), f.size(), f.data(), scratch);
    double sum = 0;
    int count = 0;
    for (size_t i = 0; i < f.size(); ++i) {
      if (std::abs(test_target[i]) > 0.5f) continue;
      sum += std::abs(f[i] - test_target[i]);
      ++count;
    }
    return sum / count;
  };
  const double initial_error = near_surface_error();

  const int n = 4096;
  const float eikonal_weight = 0.1f;
  std::vector<float> points, target, f(n), grad(3 * n), dl_df(n), dl_dgrad(3 * n);
  double eikonal = 0;
  FieldBatch batch;
  for (int step = 0; step < 300; ++step) {
    sample(n, points, target);
    field.ForwardForTraining(points.data(), n, f.data(), grad.data(), batch);
    eikonal = 0;
    for (int i = 0; i < n; ++i) {
      dl_df[i] = 2 * (f[i] - target[i]) / n;
      const Eigen::Map<const Eigen::Vector3f> g(grad.data() + 3 * i);
      const float norm = std::max(g.norm(), 1e-12f);
      eikonal += (norm - 1) * (norm - 1) / n;
      Eigen::Map<Eigen::Vector3f>(dl_dgrad.data() + 3 * i) =
          eikonal_weight * 2 * (norm - 1) / norm / n * g;
    }
    field.Backward(batch, dl_df.data(), dl_dgrad.data());
    adam.Step(store);
  }
  // Training brings f close to the sdf within 0.5 of the surface, and the eikonal term
  // (‖∇f‖ − 1)² down from ≈ 0.64 at the initialisation (‖∇ₓf‖ ≈ 2/extent = 0.2).
  const double final_error = near_surface_error();
  EXPECT_GT(initial_error, 0.1);
  EXPECT_LT(final_error, 0.05) << "initial " << initial_error;
  EXPECT_LT(eikonal, 0.1);
}

TEST(ParameterStore, GroupsAndTouchedRows) {
  ParameterStore store;
  const ParameterGroupId a = store.AddGroup("table", 8, {0.01, 0.0, 2});
  const ParameterGroupId b = store.AddGroup("s", 1, {0.001, 0.0, 0});
  EXPECT_EQ(store.size(), 9u);
  EXPECT_EQ(store.group(b).offset, 8u);
  EXPECT_EQ(store.Find("s"), b);
  EXPECT_FALSE(store.Find("nope"));
  EXPECT_EQ(store.touched_rows(a).size(), 4u);
  EXPECT_TRUE(store.touched_rows(b).empty());
  EXPECT_THROW(store.AddGroup("s", 1, {}), InputError);
  EXPECT_THROW(store.AddGroup("odd", 3, {0.01, 0.0, 2}), InputError);
  EXPECT_THROW(store.AddGroup("neg", 3, {-1.0, 0.0, 0}), InputError);
  store.gradients(a)[2] = 1;
  store.touched_rows(a)[1] = 1;
  store.gradients(b)[0] = 2;
  store.ZeroGradients();
  EXPECT_EQ(store.gradients(a)[2], 0.0f);
  EXPECT_EQ(store.touched_rows(a)[1], 0);
  EXPECT_EQ(store.gradients(b)[0], 0.0f);

  // A table of 70 rows (the last of its blocks of 32 rows partial): touched rows in the
  // first and the last block are cleared, with their flags.
  const ParameterGroupId c = store.AddGroup("long", 140, {0.01, 0.0, 2});
  for (int row : {0, 31, 64, 69}) {
    store.gradients(c)[2 * row] = 1;
    store.gradients(c)[2 * row + 1] = -1;
    store.touched_rows(c)[row] = 1;
  }
  store.ZeroGradients();
  for (float g : store.gradients(c)) EXPECT_EQ(g, 0.0f);
  for (std::uint8_t t : store.touched_rows(c)) EXPECT_EQ(t, 0);
}

}  // namespace
}  // namespace semfield
