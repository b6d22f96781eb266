#include "semfield/render/occupancy_grid.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace semfield {
namespace {

// SDF of a sphere of radius 2 at the origin.
void Sphere(const float* p, std::size_t n, float* f) {
  for (std::size_t i = 0; i < n; ++i)
    f[i] =
        std::sqrt(p[3 * i] * p[3 * i] + p[3 * i + 1] * p[3 * i + 1] + p[3 * i + 2] * p[3 * i + 2]) -
        2.0f;
}

TEST(OccupancyGrid, KeepsEveryCellTheSurfaceCrossesAndDropsFarOnes) {
  const SceneBox box{Eigen::Vector3d::Constant(-5), Eigen::Vector3d::Constant(5)};
  OccupancyOptions options;
  options.resolution = 32;
  OccupancyGrid grid(box, options);
  std::mt19937_64 rng(1);
  for (double s : {20.0, 5000.0}) {  // early training and a very sharp field
    for (int update = 0; update < 200; ++update) grid.Update(Sphere, s, 0.0474, rng);
    // Points on the sphere: their cells must be occupied.
    std::mt19937 prng(2);
    std::normal_distribution<double> n(0, 1);
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p = 2.0 * Eigen::Vector3d(n(prng), n(prng), n(prng)).normalized();
      ASSERT_TRUE(grid.Occupied(p)) << "s=" << s << " lost the surface at " << p.transpose();
    }
    EXPECT_FALSE(grid.Occupied({0, 0, 0}));        // deep inside
    EXPECT_FALSE(grid.Occupied({4.5, 4.5, 4.5}));  // far outside
  }
  // A shell of cells around r = 2: far less than the whole box.
  EXPECT_LT(grid.OccupiedFraction(), 0.15);
}

// After the warm-up, updates visit a sample of the cells (nerfacc's rule): the surface stays
// occupied, a region the surface has left is emptied by decay, and an update evaluates at
// most half the cells.
TEST(OccupancyGrid, SampledUpdatesFollowAMovingSurface) {
  const SceneBox box{Eigen::Vector3d::Constant(-5), Eigen::Vector3d::Constant(5)};
  OccupancyOptions options;
  options.resolution = 32;
  OccupancyGrid grid(box, options);
  std::mt19937_64 rng(3);
  std::size_t largest_batch = 0;
  auto counting = [&](float shift) {
    return [&, shift](const float* p, std::size_t n, float* f) {
      largest_batch = std::max(largest_batch, n);
      std::vector<float> q(p, p + 3 * n);
      for (std::size_t i = 0; i < n; ++i) q[3 * i] -= shift;
      Sphere(q.data(), n, f);
    };
  };
  for (int update = 0; update < 16; ++update) grid.Update(counting(0), 50.0, 0.0474, rng);
  largest_batch = 0;
  // The sphere moves by +2 along x; sampled updates only from now on.
  for (int update = 0; update < 300; ++update)
    grid.Update(counting(2.0f), 50.0, 0.0474, rng, false);
  EXPECT_LE(largest_batch, grid.CellCount() / 2);
  std::mt19937 prng(4);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p =
        Eigen::Vector3d(2, 0, 0) + 2.0 * Eigen::Vector3d(n(prng), n(prng), n(prng)).normalized();
    ASSERT_TRUE(grid.Occupied(p)) << "lost the moved surface at " << p.transpose();
  }
  EXPECT_FALSE(grid.Occupied({-2, 0, 0}));  // on the old sphere only
  EXPECT_LT(grid.OccupiedFraction(), 0.15);
}

// A cell is marked inside only when all of it lies deeper in the solid than −ln(1/ε)/s, so
// a ray that reaches it from outside keeps less than ε of its transmittance.
TEST(OccupancyGrid, MarksOnlyCellsDeepInsideTheSolid) {
  const SceneBox box{Eigen::Vector3d::Constant(-5), Eigen::Vector3d::Constant(5)};
  OccupancyOptions options;
  options.resolution = 32;
  const double s = 50;
  const double depth = std::log(1.0 / options.stop_transmittance) / s;  // 0.18
  OccupancyGrid grid(box, options);
  options.stop_transmittance = 0;
  OccupancyGrid no_stop(box, options);
  std::mt19937_64 rng(5);
  for (int update = 0; update < 20; ++update) {
    grid.Update(Sphere, s, 0.0474, rng);
    no_stop.Update(Sphere, s, 0.0474, rng);
  }
  std::mt19937 prng(6);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3d direction = Eigen::Vector3d(n(prng), n(prng), n(prng)).normalized();
    const double shallow = 2 - depth + u(prng) * (3 - 2 + depth);  // radius 1.82 … 3
    ASSERT_FALSE(grid.Inside(shallow * direction)) << "radius " << shallow;
    // The cells of 0.31 have a half-diagonal of 0.27: cells within 2 − 0.18 − 2·0.27 are whole
    // and deep enough.
    const double deep = u(prng) * 1.2;
    ASSERT_TRUE(grid.Inside(deep * direction)) << "radius " << deep;
    ASSERT_FALSE(no_stop.Inside(deep * direction));
  }
  EXPECT_EQ(std::count(no_stop.inside().begin(), no_stop.inside().end(), 1), 0);
}

TEST(OccupancyGrid, StartsFullyOccupied) {
  OccupancyGrid grid({Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()}, {});
  EXPECT_EQ(grid.OccupiedFraction(), 1.0);
}

}  // namespace
}  // namespace semfield
