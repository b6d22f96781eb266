#include "semfield/render/ray_marcher.h"

#include <random>

#include <gtest/gtest.h>

#include "semfield/render/compositing.h"

namespace semfield {
namespace {

const SceneBox kBox{Eigen::Vector3d::Constant(-5), Eigen::Vector3d::Constant(5)};

TEST(RayMarcher, SamplesCoverTheChordAtStepLength) {
  std::vector<Ray> rays = {{{0, 0, -20}, {0, 0, 1}},
                           {{-20, 0.5, 0.5}, Eigen::Vector3d(1, 0.01, 0.02).normalized()},
                           {{9, 9, 9}, {0, 0, 1}}};  // misses
  RaySampleBatch batch;
  MarchOptions options;
  MarchRays(rays, kBox, nullptr, options, 7, batch);
  ASSERT_EQ(batch.RayCount(), 3u);
  for (int r = 0; r < 2; ++r) {
    const auto chord = kBox.Intersect(rays[r]);
    double covered = 0;
    for (auto i = batch.ray_begin[r]; i < batch.ray_begin[r + 1]; ++i) {
      covered += batch.step[i];
      EXPECT_GE(batch.t[i], chord->first);
      EXPECT_LE(batch.t[i], chord->second);
      const Eigen::Vector3d p(batch.position[3 * i], batch.position[3 * i + 1],
                              batch.position[3 * i + 2]);
      EXPECT_TRUE(kBox.Contains(p));
      // Interior intervals are whole steps; the first and last are clipped by the box.
      if (i > batch.ray_begin[r] + 1 && i + 1 < batch.ray_begin[r + 1]) {
        EXPECT_NEAR(batch.t[i] - batch.t[i - 1], options.step, 1e-5);
      }
    }
    // Up to half a step at the entry may be skipped by the jitter.
    EXPECT_NEAR(covered, chord->second - chord->first, 0.5 * options.step + 1e-4);
  }
  EXPECT_EQ(batch.ray_begin[3] - batch.ray_begin[2], 0);
}

// A window keeps exactly the unwindowed intervals that overlap it; an empty one keeps none.
TEST(RayMarcher, WindowKeepsTheSameIntervalsThatOverlapIt) {
  const std::vector<Ray> rays = {{{0, 0, -20}, {0, 0, 1}}, {{0, 1, -20}, {0, 0, 1}}};
  const std::vector<Eigen::Vector2f> windows = {{17.0f, 19.5f}, {1.0f, 0.0f}};
  MarchOptions options;
  RaySampleBatch all, windowed;
  MarchRays(rays, kBox, nullptr, options, 3, all);
  MarchRays(rays, kBox, nullptr, options, 3, windowed, windows);
  std::vector<float> expected;
  for (std::int64_t i = all.ray_begin[0]; i < all.ray_begin[1]; ++i)
    if (all.t[i] + 0.5f * all.step[i] > windows[0].x() &&
        all.t[i] - 0.5f * all.step[i] < windows[0].y())
      expected.push_back(all.t[i]);
  ASSERT_EQ(windowed.ray_begin[1] - windowed.ray_begin[0],
            static_cast<std::int64_t>(expected.size()));
  for (std::size_t k = 0; k < expected.size(); ++k)
    EXPECT_FLOAT_EQ(windowed.t[windowed.ray_begin[0] + k], expected[k]);
  EXPECT_EQ(windowed.ray_begin[2], windowed.ray_begin[1]);  // the empty window
}

TEST(RayMarcher, StratifiedOffsetsAreSeededAndVaried) {
  const std::vector<Ray> rays(64, Ray{{0, 0, -20}, {0, 0, 1}});
  RaySampleBatch a, b, c;
  MarchRays(rays, kBox, nullptr, {}, 1, a);
  MarchRays(rays, kBox, nullptr, {}, 1, b);
  MarchRays(rays, kBox, nullptr, {}, 2, c);
  EXPECT_EQ(a.t, b.t);
  EXPECT_NE(a.t, c.t);
  // Offsets of the 64 identical rays spread over the step.
  double lo = 1e9, hi = -1e9;
  for (std::size_t r = 0; r < 64; ++r) {
    const double second = a.t[a.ray_begin[r] + 1];
    lo = std::min(lo, second);
    hi = std::max(hi, second);
  }
  EXPECT_GT(hi - lo, 0.8 * MarchOptions{}.step);
}

TEST(RayMarcher, SkipsEmptyCells) {
  OccupancyOptions options;
  options.resolution = 16;
  OccupancyGrid grid(kBox, options);
  std::mt19937_64 rng(3);
  // Solid above the plane z = 1: only cells near it survive; rays end in the solid.
  auto plane = [](const float* p, std::size_t n, float* f) {
    for (std::size_t i = 0; i < n; ++i) f[i] = 1.0f - p[3 * i + 2];
  };
  for (int i = 0; i < 50; ++i) grid.Update(plane, 200.0, 0.0474, rng);
  const std::vector<Ray> rays = {{{0.3, 0.2, -20}, {0, 0, 1}}};
  RaySampleBatch batch;
  MarchRays(rays, kBox, &grid, {}, 5, batch);
  ASSERT_GT(batch.SampleCount(), 0u);
  for (std::size_t i = 0; i < batch.SampleCount(); ++i)
    EXPECT_NEAR(batch.position[3 * i + 2], 1.0, 1.3);
  EXPECT_LT(batch.SampleCount(), 60u);  // of the 211 without skipping
}

// Rays that end in cells marked inside the solid render what they render when they march on
// through it, with far fewer samples.
TEST(RayMarcher, EndsRaysInsideTheSolidWithoutChangingWhatTheyRender) {
  const double radius = 2, s = 50;
  auto sphere = [&](const float* p, std::size_t n, float* f) {
    for (std::size_t i = 0; i < n; ++i)
      f[i] =
          static_cast<float>(Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]).norm() - radius);
  };
  OccupancyOptions options;
  options.resolution = 64;
  OccupancyGrid stop(kBox, options);
  options.stop_transmittance = 0;
  OccupancyGrid through(kBox, options);
  std::mt19937_64 rng_stop(8), rng_through(8);  // the same points, so the same occupancy
  for (int i = 0; i < 20; ++i) {
    stop.Update(sphere, s, 0.0474, rng_stop);
    through.Update(sphere, s, 0.0474, rng_through);
  }
  // Rays from every side toward points within the sphere's silhouette, some grazing.
  std::mt19937 prng(9);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Ray> rays;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(n(prng), n(prng), n(prng)).normalized();
    const Eigen::Vector3d aim(u(prng) * radius, u(prng) * radius, u(prng) * radius);
    rays.push_back({aim - 20 * d, d});
  }
  RaySampleBatch a, b;
  MarchRays(rays, kBox, &stop, {}, 11, a);
  MarchRays(rays, kBox, &through, {}, 11, b);
  EXPECT_LT(a.SampleCount(), 0.75 * b.SampleCount());
  auto render = [&](const RaySampleBatch& batch, std::size_t r) {
    const std::int64_t begin = batch.ray_begin[r], count = batch.ray_begin[r + 1] - begin;
    std::vector<double> f(count), g(3 * count), t(count), dt(count);
    for (std::int64_t k = 0; k < count; ++k) {
      const Eigen::Vector3d p(batch.position[3 * (begin + k)], batch.position[3 * (begin + k) + 1],
                              batch.position[3 * (begin + k) + 2]);
      f[k] = p.norm() - radius;
      const Eigen::Vector3d normal = p.normalized();
      for (int c = 0; c < 3; ++c) g[3 * k + c] = normal[c];
      t[k] = batch.t[begin + k];
      dt[k] = batch.step[begin + k];
    }
    return CompositeRay<double>({f.data(), g.data(), t.data(), dt.data(), static_cast<int>(count)},
                                rays[r].direction, NeusSettings{s, 0.0});
  };
  int hits = 0;
  for (std::size_t r = 0; r < rays.size(); ++r) {
    const auto ended = render(a, r), full = render(b, r);
    hits += full.opacity > 0.5;
    ASSERT_NEAR(ended.opacity, full.opacity, 1e-3) << "ray " << r;
    ASSERT_NEAR(ended.depth, full.depth, 1e-3) << "ray " << r;
    ASSERT_LT((ended.normal_sum - full.normal_sum).norm(), 1e-3) << "ray " << r;
  }
  EXPECT_GT(hits, 200);
}

}  // namespace
}  // namespace semfield
